//! Save/load round trip and typed errors for malformed model files.

use railcosim_anfis::benchmarks;
use railcosim_anfis::{Anfis, AnfisError, TrainOptions};
use serde_json::Value;

fn trained_model() -> Anfis {
    let (trn, chk) = benchmarks::three_input_datasets().unwrap();
    let mut m = Anfis::new_genparam(&[2, 3, 2], &trn).unwrap();
    m.set_input_names(&["x", "y", "z"]).unwrap();
    m.set_output_name("o").unwrap();
    let opts = TrainOptions {
        epochs: 15,
        step_size: 0.1,
        ..TrainOptions::default()
    };
    m.train(&trn, Some(&chk), &opts, None).unwrap();
    m
}

fn probe_points() -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                // Inside and outside the training range, including odd fractions.
                pts.push([
                    -1.0 + 1.013 * i as f64,
                    0.5 + 0.77 * j as f64,
                    1.0 + 0.6180339887 * k as f64,
                ]);
            }
        }
    }
    pts
}

fn json_of(m: &Anfis) -> Value {
    serde_json::from_str(&m.to_json().unwrap()).unwrap()
}

fn load_value(v: &Value) -> Result<Anfis, AnfisError> {
    Anfis::from_json(&serde_json::to_string_pretty(v).unwrap())
}

#[test]
fn round_trip_is_bit_identical() {
    let m = trained_model();
    let text = m.to_json().unwrap();
    let back = Anfis::from_json_expecting(&text, 3).unwrap();
    assert_eq!(back, m);
    assert_eq!(back.to_json().unwrap(), text);
    let mut s1 = m.scratch();
    let mut s2 = back.scratch();
    for p in probe_points() {
        assert_eq!(
            m.eval(&p, &mut s1).to_bits(),
            back.eval(&p, &mut s2).to_bits(),
            "{p:?}"
        );
    }
    assert_eq!(back.input_names(), &["x", "y", "z"]);
    assert_eq!(back.output_name(), "o");
    assert_eq!(back.n_mfs(), &[2, 3, 2]);
    assert_eq!(back.input_ranges()[0].min, 1.0);
    assert_eq!(back.input_ranges()[2].max, 6.0);
    // Human-readable: named fields, one object per MF.
    assert!(text.contains("\"format\": \"railcosim-anfis\""), "{text}");
    assert!(text.contains("\"version\": 1"), "{text}");
    assert!(text.contains("\"consequents\""), "{text}");
}

#[test]
fn save_and_load_a_file() {
    let m = trained_model();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    m.save(&path).unwrap();
    let back = Anfis::load_expecting(&path, 3).unwrap();
    assert_eq!(back, m);
    // Wrong expected input count: the error names the file and the mismatch.
    let e = Anfis::load_expecting(&path, 4).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("model.json"), "{msg}");
    assert!(msg.contains("expected 4 inputs, found 3"), "{msg}");
    match e {
        AnfisError::InFile { source, .. } => {
            assert!(matches!(
                *source,
                AnfisError::InputCountMismatch {
                    expected: 4,
                    found: 3,
                    ..
                }
            ))
        }
        other => panic!("unexpected {other:?}"),
    }
    // Malformed content in a file.
    std::fs::write(&path, "{ \"format\": \"railcosim-anfis\", ").unwrap();
    let e = Anfis::load(&path).unwrap_err();
    assert!(
        matches!(&e, AnfisError::InFile { source, .. } if matches!(**source, AnfisError::Json(_)))
    );
    assert!(e.to_string().contains("line"), "{e}");
    dir.close().unwrap();
    assert!(matches!(Anfis::load(&path), Err(AnfisError::Io { .. })));
}

#[test]
fn malformed_json_is_reported_with_its_position() {
    let e = Anfis::from_json("{\n  \"format\": \"railcosim-anfis\",\n  \"version\": 1,\n  oops\n}")
        .unwrap_err();
    assert!(matches!(e, AnfisError::Json(_)), "{e:?}");
    assert!(e.to_string().contains("line 4"), "{e}");
    assert!(matches!(Anfis::from_json(""), Err(AnfisError::Json(_))));
}

#[test]
fn foreign_or_newer_files_are_rejected_up_front() {
    let m = trained_model();
    let mut v = json_of(&m);
    v["format"] = Value::from("matlab-fis");
    let e = load_value(&v).unwrap_err();
    assert!(matches!(e, AnfisError::WrongFormat { .. }), "{e:?}");
    assert!(e.to_string().contains("matlab-fis"), "{e}");

    let mut v = json_of(&m);
    v.as_object_mut().unwrap().remove("format");
    assert!(matches!(
        load_value(&v),
        Err(AnfisError::WrongFormat { .. })
    ));

    let mut v = json_of(&m);
    v["version"] = Value::from(2);
    let e = load_value(&v).unwrap_err();
    assert!(matches!(e, AnfisError::UnsupportedVersion { .. }), "{e:?}");
    assert!(e.to_string().contains("version 2"), "{e}");

    let mut v = json_of(&m);
    v["model"] = Value::from("mamdani");
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("model"), "{e}");
}

#[test]
fn dimension_mismatches_say_what_and_where() {
    let m = trained_model();
    assert_eq!(m.n_rules(), 12);

    // One consequent row too few.
    let mut v = json_of(&m);
    v["output"]["consequents"].as_array_mut().unwrap().pop();
    let e = load_value(&v).unwrap_err();
    assert!(
        matches!(
            e,
            AnfisError::ConsequentCount {
                expected: 12,
                found: 11
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("12 rules"), "{e}");

    // A consequent row of the wrong length.
    let mut v = json_of(&m);
    v["output"]["consequents"][5]
        .as_array_mut()
        .unwrap()
        .push(Value::from(0.0));
    let e = load_value(&v).unwrap_err();
    assert!(
        matches!(
            e,
            AnfisError::ConsequentLength {
                rule: 5,
                expected: 4,
                found: 5
            }
        ),
        "{e:?}"
    );

    // Removing an MF changes the rule count: 2*2*2 = 8 rules but 12 rows.
    let mut v = json_of(&m);
    v["inputs"][1]["mfs"].as_array_mut().unwrap().pop();
    assert!(matches!(
        load_value(&v),
        Err(AnfisError::ConsequentCount {
            expected: 8,
            found: 12
        })
    ));

    // An input without MFs.
    let mut v = json_of(&m);
    v["inputs"][2]["mfs"] = Value::Array(vec![]);
    assert!(matches!(
        load_value(&v),
        Err(AnfisError::NoMembershipFunctions { input: 2 })
    ));

    // Zero half-width.
    let mut v = json_of(&m);
    v["inputs"][1]["mfs"][0]["a"] = Value::from(0.0);
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("inputs[1].mfs[0].a"), "{e}");

    // Reversed range.
    let mut v = json_of(&m);
    v["inputs"][0]["min"] = Value::from(10.0);
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("inputs[0]"), "{e}");

    // Missing field, wrong type, unknown field: serde's message with line and column.
    let mut v = json_of(&m);
    v["inputs"][0].as_object_mut().unwrap().remove("mfs");
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("missing field `mfs`"), "{e}");
    let mut v = json_of(&m);
    v["inputs"][0]["mfs"][0]["b"] = Value::from("two");
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("invalid type"), "{e}");
    assert!(e.to_string().contains("line"), "{e}");
    let mut v = json_of(&m);
    v["inputs"][0]["mfs"][0]["d"] = Value::from(1.0);
    let e = load_value(&v).unwrap_err();
    assert!(e.to_string().contains("unknown field `d`"), "{e}");

    // Empty name.
    let mut v = json_of(&m);
    v["inputs"][0]["name"] = Value::from("");
    assert!(matches!(
        load_value(&v),
        Err(AnfisError::InvalidNames { .. })
    ));

    // Caller expects another input count.
    let text = m.to_json().unwrap();
    let e = Anfis::from_json_expecting(&text, 2).unwrap_err();
    assert!(
        matches!(
            e,
            AnfisError::InputCountMismatch {
                expected: 2,
                found: 3,
                ..
            }
        ),
        "{e:?}"
    );
}
