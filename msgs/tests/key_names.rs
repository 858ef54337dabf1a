//! Key expressions built from run ids and node names cannot be widened or split by a crafted
//! name: every accepted name is one key segment without wildcard characters, and every name
//! holding `/`, `*`, `$`, `?` or `#` is refused.

use proptest::prelude::*;
use railcosim_msgs::keys;
use railcosim_msgs::SenderId;

/// Characters that split (`/`) or widen (`*`, `**`, `$*`) a Zenoh key expression, or that
/// Zenoh reserves (`?` starts selector parameters, `#` is reserved).
const SPECIAL: [char; 5] = ['/', '*', '$', '?', '#'];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn accepted_names_give_keys_of_fixed_shape(
        run in "[A-Za-z0-9_.-]{1,40}",
        node in "[A-Za-z0-9_-]{1,16}",
    ) {
        prop_assert!(keys::valid_run_id(&run));
        prop_assert!(SenderId::new(&node).is_ok());
        for (key, segments) in [
            (keys::port(&run, &node, "state"), 4),
            (keys::alive(&run, &node), 4),
            (keys::done(&run, &node), 5),
            (keys::admin(&run, &node, "strategy"), 5),
            (keys::launcher(&run, &node), 5),
        ] {
            prop_assert_eq!(key.split('/').count(), segments, "{}", key);
            prop_assert!(!key.contains(&SPECIAL[1..]), "{}", key);
            prop_assert_eq!(key.split('/').nth(1), Some(run.as_str()));
        }
    }

    #[test]
    fn names_with_a_special_character_are_refused(
        head in "[A-Za-z0-9_-]{0,6}",
        special in prop::sample::select(SPECIAL.to_vec()),
        tail in "[A-Za-z0-9_-]{0,6}",
    ) {
        let name = format!("{head}{special}{tail}");
        prop_assert!(!keys::valid_run_id(&name), "{}", name);
        prop_assert!(keys::parse_run_id(&name).is_err(), "{}", name);
        prop_assert!(SenderId::new(&name).is_err(), "{}", name);
    }
}

#[test]
fn the_wildcards_themselves_are_refused() {
    for name in ["*", "**", "$*", "a/b", "", "run?x=1", "#"] {
        assert!(!keys::valid_run_id(name), "{name:?}");
        assert!(SenderId::new(name).is_err(), "{name:?}");
    }
}
