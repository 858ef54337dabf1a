//! The inverse damper model shipped in `data/inverse-mr.json` (the default of `sa-c`) is
//! what `railcosim anfis identify-damper` produces from its seed: regenerated here with the
//! same library call and options (seed 1, 50 epochs, rail scale), every parameter must
//! agree to 1e-12 (relative). The forward model of the same run must reach the paper's
//! Table 2 (E_t 0.0869, E_x 0.0573, E_xdot 0.1136 over 10 s) or better.
//!
//! Cost: data generation plus 50 epochs of each 27-rule model on 25 000 samples, about
//! 10 s of CPU in release (the two models train side by side).

use railcosim_anfis::Anfis;
use railcosim_controller::inverse::SHIPPED_INVERSE_JSON;
use railcosim_identify::{identify, IdentifyOptions, PAPER_TABLE2};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn shipped_inverse_model_is_reproduced_and_the_forward_model_meets_table_2() {
    let shipped =
        Anfis::from_json_expecting(SHIPPED_INVERSE_JSON, 3).expect("shipped model parses");
    let found = identify(&IdentifyOptions::shipped()).expect("identification runs");
    let n = found.report.forward_norms;
    for (e, paper, name) in [
        (n.e_t, PAPER_TABLE2[0], "E_t"),
        (n.e_x, PAPER_TABLE2[1], "E_x"),
        (n.e_xdot, PAPER_TABLE2[2], "E_xdot"),
    ] {
        assert!(
            e <= paper,
            "forward model {name} = {e:.4}, paper Table 2: {paper}"
        );
    }
    let fresh = found.inverse;
    assert_eq!(fresh.n_mfs(), shipped.n_mfs());
    for j in 0..3 {
        let (a, b) = (
            fresh.memberships(j).unwrap(),
            shipped.memberships(j).unwrap(),
        );
        for (m, n) in a.iter().zip(b) {
            assert!(
                close(m.a, n.a) && close(m.b, n.b) && close(m.c, n.c),
                "input {j}: {m:?} vs {n:?}"
            );
        }
        let (r, s) = (fresh.input_ranges()[j], shipped.input_ranges()[j]);
        assert!(
            close(r.min, s.min) && close(r.max, s.max),
            "range {j}: {r:?} vs {s:?}"
        );
    }
    for i in 0..27 {
        for (p, q) in fresh
            .consequent(i)
            .unwrap()
            .iter()
            .zip(shipped.consequent(i).unwrap())
        {
            assert!(close(*p, *q), "rule {i}: {p} vs {q}");
        }
    }
    assert_eq!(fresh.input_names(), shipped.input_names());
    // The fit is a usable inverse: RMSE below 10 % of the full command.
    assert!(
        found.report.inverse.rmse_chk < 0.1,
        "{:?}",
        found.report.inverse
    );
    // On this platform the file is bit-identical too.
    let text = format!("{}\n", fresh.to_json().unwrap());
    if text != SHIPPED_INVERSE_JSON {
        eprintln!("note: parameters agree to 1e-12 but the JSON text differs in the last digits");
    }
}
