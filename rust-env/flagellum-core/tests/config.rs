//! Config parsing and validation: every built-in parses and resolves to the
//! thesis's numbers; bad input names the field.

use flagellum_core::Error;
use flagellum_core::config::{BUILTIN_NAMES, RobotConfig, builtin};

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidConfig { field, .. } => field,
        other => panic!("expected InvalidConfig, got {other:?}"),
    }
}

#[test]
fn builtins_parse_and_resolve() {
    for name in BUILTIN_NAMES {
        let cfg = builtin(name).unwrap();
        cfg.resolve().unwrap();
        assert_eq!(cfg.name, name);
    }
}

#[test]
fn six_link_drag_is_table_5_1() {
    let (links, joints) = builtin("six_link").unwrap().resolve().unwrap();
    assert_eq!(links.length.len(), 7);
    for i in 0..7 {
        assert!((links.c_par[i] - 0.0276).abs() < 5e-5, "{}", links.c_par[i]);
        assert!(
            (links.c_perp[i] - 0.0553).abs() < 5e-5,
            "{}",
            links.c_perp[i]
        );
    }
    assert!((links.mass[6] - 0.0229).abs() < 1e-12 && (links.mass[0] - 0.0687).abs() < 1e-12);
    assert!(joints.actuated.iter().all(|a| *a));
}

#[test]
fn unknown_fields_are_named_with_their_path() {
    let e = RobotConfig::from_toml("[body]\nn_link = 3\n").unwrap_err();
    assert_eq!(field_of(e.clone()), "body.n_link");
    assert!(e.to_string().contains("unknown field"));
    let e =
        RobotConfig::from_json(r#"{"fluid": {"flow": {"kind": "uniform", "velocity": [1, "x"]}}}"#)
            .unwrap_err();
    assert!(field_of(e).starts_with("fluid.flow"));
}

#[test]
fn out_of_range_values_are_named() {
    let cases = [
        ("[body]\nlength = -0.1\n", "body.length"),
        ("[body]\nn_links = 1\n", "body.n_links"),
        ("[fluid]\nviscosity = 0.0\n", "fluid.viscosity"),
        ("[fluid]\ndensity = nan\n", "fluid.density"),
        ("[body]\nlengths = [0.1, 0.1, 0.1]\n", "body.lengths"),
        (
            "[joints]\nstiffness = [1.0, -1.0, 0, 0, 0, 0]\n",
            "joints.stiffness[1]",
        ),
        ("[body]\nradius = 0.2\n", "body.c_par"),
        ("[waveform]\nfrequency = -1.0\n", "waveform.frequency"),
    ];
    for (text, field) in cases {
        let cfg = RobotConfig::from_toml(text);
        let err = match cfg {
            Ok(c) => c.resolve().unwrap_err(),
            Err(e) => e,
        };
        assert_eq!(field_of(err), field, "for {text:?}");
    }
}

#[test]
fn medium_re_without_inertia_is_rejected() {
    let cfg = RobotConfig::from_toml(
        "model = \"medium_re\"\n[body]\nmass = 0.0\nhead_mass = 0.0\nca_perp = 0.0\n",
    )
    .unwrap();
    assert!(field_of(cfg.resolve().unwrap_err()).starts_with("body.masses"));
}
