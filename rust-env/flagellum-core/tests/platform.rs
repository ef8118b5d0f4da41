//! The hydraulic piston-pump platform (MODEL.md section 8, last paragraph):
//! volume conservation, convergence to the electrical model under tight
//! tracking, stability and physiology with Table 6.9's gains, bad input.

use flagellum_core::cardio::*;

const CONTROLLERS: [Controller; 4] = [
    Controller::Fbl,
    Controller::FblFd,
    Controller::Pid,
    Controller::Fpd,
];

fn run(cfg: PlatformConfig) -> PlatformBeat {
    platform_beat(&CvsParams::default(), &cfg, &CvsNumerics::default()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn every_controller_conserves_volume_tracks_and_stays_physiological() {
    for reference in [Reference::Elastance, Reference::Electrical] {
        for controller in CONTROLLERS {
            let b = run(PlatformConfig {
                controller,
                reference,
                ..Default::default()
            });
            let i = b.indices;
            println!(
                "{reference:?} {controller:?}: MSE {:.2} mmHg^2, SV {:.2}, AP {:.1}/{:.1}, LVP {:.1}",
                b.mse_mmhg2, i.sv_ml, i.ap_sys_mmHg, i.ap_dia_mmHg, i.lvp_max_mmHg
            );
            assert!(b.vtot_drift_ml < 1e-9, "drift {}", b.vtot_drift_ml);
            assert!((i.vtot_ml - 309.0).abs() < 1e-9);
            assert!(
                b.mse_mmhg2.is_finite() && b.mse_mmhg2 < 100.0,
                "MSE {}",
                b.mse_mmhg2
            );
            // Table 6.7/6.8 clinical ranges (Table 6.10's platform values lie in them too)
            assert!((60.0..=100.0).contains(&i.sv_ml));
            assert!(
                (90.0..=140.0).contains(&i.ap_sys_mmHg) && (60.0..=90.0).contains(&i.ap_dia_mmHg)
            );
            assert!((100.0..=140.0).contains(&i.lvp_max_mmHg));
            assert!(
                (77.0..=195.0).contains(&i.lvv_max_ml) && (19.0..=72.0).contains(&i.lvv_min_ml)
            );
            // flow balance on the settled beat
            assert!(rel(i.f_mean_ml_s, i.sv_ml / 0.8) < 1e-3);
        }
    }
}

#[test]
fn tight_feedback_linearization_reproduces_the_electrical_model() {
    let cvs = settled_beat(&CvsParams::default(), &CvsNumerics::default())
        .unwrap()
        .indices;
    let b = run(PlatformConfig {
        lambda: Some(1000.0),
        filter_cutoff: 5000.0,
        ..Default::default()
    });
    let i = b.indices;
    println!(
        "tight FBL: MSE {:.4}, SV {} vs {}",
        b.mse_mmhg2, i.sv_ml, cvs.sv_ml
    );
    assert!(b.mse_mmhg2 < 0.5);
    for (name, a, c) in [
        ("SV", i.sv_ml, cvs.sv_ml),
        ("AP sys", i.ap_sys_mmHg, cvs.ap_sys_mmHg),
        ("AP dia", i.ap_dia_mmHg, cvs.ap_dia_mmHg),
        ("LVP max", i.lvp_max_mmHg, cvs.lvp_max_mmHg),
        ("LVV max", i.lvv_max_ml, cvs.lvv_max_ml),
        ("LVV min", i.lvv_min_ml, cvs.lvv_min_ml),
        ("LAP max", i.lap_max_mmHg, cvs.lap_max_mmHg),
    ] {
        assert!(rel(a, c) < 5e-3, "{name}: platform {a} vs electrical {c}");
    }
}

/// With the measurement filter w_c/(s + w_c) the FBL loop has the characteristic
/// polynomial s^2 + 2 w_c s + w_c lambda: raising lambda speeds it up while
/// lambda < w_c (real poles) and makes it ring above (complex poles).
#[test]
fn raising_lambda_improves_fbl_tracking() {
    let mses: Vec<f64> = [10.0, 20.0, 40.0, 80.0]
        .iter()
        .map(|&l| {
            run(PlatformConfig {
                lambda: Some(l),
                ..Default::default()
            })
            .mse_mmhg2
        })
        .collect();
    println!("FBL MSE vs lambda 10, 20, 40, 80: {mses:?}");
    assert!(mses.windows(2).all(|w| w[1] < w[0]));
    let ringing = run(PlatformConfig {
        lambda: Some(400.0),
        ..Default::default()
    })
    .mse_mmhg2;
    assert!(ringing > mses[3], "lambda 400 > w_c: {ringing}");
}

#[test]
fn electrical_reference_at_other_heart_rates() {
    for hr in [60.0, 90.0] {
        let p = CvsParams {
            hr,
            ..Default::default()
        };
        let cfg = PlatformConfig {
            reference: Reference::Electrical,
            controller: Controller::Fpd,
            ..Default::default()
        };
        let b = platform_beat(&p, &cfg, &CvsNumerics::default()).unwrap();
        let cvs = settled_beat(&p, &CvsNumerics::default()).unwrap();
        // the reference is the electrical LVP, sample by sample
        for (r, x) in b
            .reference
            .iter()
            .zip(&cvs.samples.x[0])
            .take(b.reference.len() - 1)
        {
            assert!((r - x).abs() < 1e-9);
        }
        assert!(b.mse_mmhg2 < 10.0, "HR {hr}: MSE {}", b.mse_mmhg2);
    }
}

#[test]
fn bad_platform_config_names_the_field() {
    for (json, field) in [
        (r#"{"controller": "lqr"}"#, "platform.controller"),
        (r#"{"alpha": 1.5}"#, "platform.alpha"),
        (r#"{"lambda": 0}"#, "platform.lambda"),
        (r#"{"piston_area": -1}"#, "platform.piston_area"),
        (
            r#"{"oustaloup_band": [1, 0.5]}"#,
            "platform.oustaloup_band[1]",
        ),
    ] {
        match PlatformConfig::from_json(json) {
            Err(flagellum_core::Error::InvalidConfig { field: f, .. }) => {
                assert_eq!(f, field, "{json}")
            }
            other => panic!("{json}: {other:?}"),
        }
    }
}
