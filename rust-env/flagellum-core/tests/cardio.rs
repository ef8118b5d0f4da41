//! Invariants and physiology of the cardiovascular model (MODEL.md section 8):
//! volume conservation, flow balance, periodicity, integrator independence,
//! the clinical ranges of Tables 6.7/6.8 and the preload/afterload responses.

use flagellum_core::cardio::*;

fn run(p: &CvsParams) -> SettledBeat {
    settled_beat(p, &CvsNumerics::default()).unwrap()
}

fn with(f: impl FnOnce(&mut CvsParams)) -> CvsParams {
    let mut p = CvsParams::default();
    f(&mut p);
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Every index of two runs as (name, value) pairs, from the serialized struct.
fn pairs(i: &HemoIndices) -> Vec<(String, f64)> {
    let v = serde_json::to_value(i).unwrap();
    v.as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| (k.clone(), x.as_f64().unwrap()))
        .collect()
}

#[test]
fn stressed_volume_is_conserved_to_round_off_over_many_beats() {
    for carotid in [true, false] {
        for method in [Method::Rk4, Method::DormandPrince] {
            let p = with(|p| p.carotid = carotid);
            let n = CvsNumerics {
                method,
                beats: 100,
                ..Default::default()
            };
            let b = settled_beat(&p, &n).unwrap();
            // V_tot(0) = (140 - 10) + 8.8*5 + (1.33 + 0.08 [+ 0.09]) * 90
            let expected = 130.0 + 44.0 + (1.33 + 0.08 + if carotid { 0.09 } else { 0.0 }) * 90.0;
            println!(
                "carotid {carotid} {method:?}: V_tot {} drift {:.3e} ml",
                b.vtot_initial_ml, b.vtot_drift_ml
            );
            assert!(rel(b.vtot_initial_ml, expected) < 1e-14);
            assert!(b.vtot_drift_ml < 1e-9, "drift {}", b.vtot_drift_ml);
            assert!(rel(b.indices.vtot_ml, expected) < 1e-11);
        }
    }
}

#[test]
fn flows_balance_on_the_settled_beat() {
    for carotid in [true, false] {
        let b = run(&with(|p| p.carotid = carotid));
        let i = b.indices;
        let co_ml_s = i.sv_ml / b.period();
        println!(
            "carotid {carotid}: Q_A {} return {} x5 {} SV/t_c {}",
            i.q_av_mean_ml_s, i.q_return_mean_ml_s, i.f_mean_ml_s, co_ml_s
        );
        assert!(rel(i.q_av_mean_ml_s, i.q_return_mean_ml_s) < 1e-4);
        assert!(rel(i.q_mitral_mean_ml_s, i.q_return_mean_ml_s) < 1e-4);
        assert!(rel(i.f_mean_ml_s, co_ml_s) < 1e-4);
        // SV from the volume range equals the volume ejected through the valve
        assert!(rel(i.ejected_ml, i.sv_ml) < 1e-4);
        assert!(rel(i.co_l_min, co_ml_s * 60.0 / 1000.0) < 1e-12);
        if !carotid {
            assert_eq!((i.lcf_max_ml_s, i.lcf_min_ml_s), (0.0, 0.0));
        } else {
            // the carotid flow reverses briefly in diastole (MODEL.md)
            assert!(i.lcf_min_ml_s < 0.0 && i.lcf_mean_ml_s > 0.0);
        }
    }
}

#[test]
fn settled_beat_is_periodic_and_independent_of_the_integrator() {
    let p = CvsParams::default();
    let base = run(&p);
    for (k, v) in pairs(&base.indices) {
        let prev = pairs(&base.previous)
            .into_iter()
            .find(|(n, _)| *n == k)
            .unwrap()
            .1;
        let scale = v.abs().max(1.0);
        assert!(
            (v - prev).abs() < 1e-4 * scale,
            "{k}: beat-to-beat change {} -> {}",
            prev,
            v
        );
    }
    let variants = [
        CvsNumerics {
            dt_max: 5e-5,
            ..Default::default()
        },
        CvsNumerics {
            method: Method::DormandPrince,
            dt_max: 1e-3,
            rtol: 1e-10,
            atol: 1e-10,
            ..Default::default()
        },
        CvsNumerics {
            beats: 30,
            ..Default::default()
        },
    ];
    for n in variants {
        let b = settled_beat(&p, &n).unwrap();
        for ((k, a), (_, c)) in pairs(&base.indices).into_iter().zip(pairs(&b.indices)) {
            assert!(
                (a - c).abs() < 2e-3 * a.abs().max(1.0),
                "{n:?}: {k} {a} vs {c}"
            );
        }
    }
}

#[test]
fn default_indices_lie_in_the_clinical_ranges_of_tables_6_7_and_6_8() {
    for kind in ElastanceKind::ALL {
        let i = run(&with(|p| p.elastance = kind)).indices;
        println!("{kind:?}: {i:?}");
        let checks = [
            ("HR", i.hr_bpm, 50.0, 90.0),
            ("systolic AP", i.ap_sys_mmHg, 90.0, 140.0),
            ("diastolic AP", i.ap_dia_mmHg, 60.0, 90.0),
            ("MAP", i.ap_mean_mmHg, 70.0, 105.0),
            ("systolic AoP", i.aop_sys_mmHg, 90.0, 140.0),
            ("diastolic AoP", i.aop_dia_mmHg, 60.0, 90.0),
            ("mean AoP", i.aop_mean_mmHg, 70.0, 105.0),
            ("CO", i.co_l_min, 4.0, 8.0),
            ("SV", i.sv_ml, 60.0, 100.0),
            ("systolic LVP", i.lvp_max_mmHg, 100.0, 140.0),
            ("end-diastolic LVP", i.lvp_ed_mmHg, 4.0, 15.0),
            ("max LVV", i.lvv_max_ml, 77.0, 195.0),
            ("min LVV", i.lvv_min_ml, 19.0, 72.0),
            // "~12" in the tables: read as at most 15 mmHg, at least 4 (normal atrial pressures)
            ("systolic LAP", i.lap_max_mmHg, 9.0, 15.0),
            ("diastolic LAP", i.lap_min_mmHg, 4.0, 15.0),
        ];
        for (name, v, lo, hi) in checks {
            assert!(
                (lo..=hi).contains(&v),
                "{kind:?}: {name} = {v} outside [{lo}, {hi}]"
            );
        }
    }
}

#[test]
fn afterload_preload_and_contractility_responses() {
    let rs: Vec<HemoIndices> = [0.8, 1.0, 1.3, 1.6]
        .iter()
        .map(|&r| run(&with(|p| p.r_s = r)).indices)
        .collect();
    let rm: Vec<HemoIndices> = [0.005, 0.02, 0.05, 0.1]
        .iter()
        .map(|&r| run(&with(|p| p.r_m = r)).indices)
        .collect();
    let dl: Vec<HemoIndices> = [1.0, 0.8, 0.6]
        .iter()
        .map(|&d| run(&with(|p| p.delta = d)).indices)
        .collect();
    for w in rs.windows(2) {
        println!(
            "R_S: SV {} -> {}, MAP {} -> {}",
            w[0].sv_ml, w[1].sv_ml, w[0].ap_mean_mmHg, w[1].ap_mean_mmHg
        );
        assert!(w[1].sv_ml < w[0].sv_ml);
        assert!(w[1].ap_mean_mmHg > w[0].ap_mean_mmHg);
        assert!(w[1].ap_dia_mmHg > w[0].ap_dia_mmHg);
    }
    for w in rm.windows(2) {
        println!("R_M: EDV {} -> {}", w[0].lvv_max_ml, w[1].lvv_max_ml);
        assert!(w[1].lvv_max_ml < w[0].lvv_max_ml);
    }
    for w in dl.windows(2) {
        println!("delta: SV {} -> {}", w[0].sv_ml, w[1].sv_ml);
        assert!(w[1].sv_ml < w[0].sv_ml);
    }
    // ESPVR: the end-systolic points of both sweeps lie on a line of slope ~E_max through ~V_0
    for (name, sweep) in [("R_S", &rs), ("R_M", &rm)] {
        let pts: Vec<(f64, f64)> = sweep.iter().map(|i| (i.esv_ml, i.esp_mmHg)).collect();
        let (slope, v_int) = espvr_fit(&pts).unwrap();
        println!(
            "{name} sweep ESPVR: slope {slope:.4} mmHg/ml, V intercept {v_int:.3} ml; points {pts:?}"
        );
        assert!(rel(slope, 2.0) < 0.05, "{name}: ESPVR slope {slope}");
        assert!(
            (v_int - 10.0).abs() < 5.0,
            "{name}: ESPVR intercept {v_int}"
        );
        for i in sweep {
            assert!(
                rel(i.es_elastance_mmHg_ml, 2.0) < 0.05,
                "{name}: E_es {}",
                i.es_elastance_mmHg_ml
            );
        }
    }
}

#[test]
fn any_heart_rate_runs_with_a_whole_beat_and_balanced_flow() {
    for hr in [50.0, 60.0, 90.0, 120.0] {
        let b = run(&with(|p| p.hr = hr));
        assert!((b.times().last().unwrap() - 60.0 / hr).abs() < 1e-12);
        let i = b.indices;
        assert!(rel(i.f_mean_ml_s, i.sv_ml * hr / 60.0) < 1e-4, "HR {hr}");
        println!(
            "HR {hr}: SV {:.2} ml, CO {:.3} l/min, MAP {:.1}",
            i.sv_ml, i.co_l_min, i.ap_mean_mmHg
        );
    }
}

#[test]
fn flow_accessor_is_x5_and_x7_and_interpolates_periodically() {
    let b = run(&CvsParams::default());
    let n = b.times().len() - 1;
    let f = b.flow_ml_s(FlowSite::DescendingAorta);
    let lcf = b.flow_ml_s(FlowSite::Carotid);
    assert_eq!(f, &b.samples.x[4][..]);
    assert_eq!(lcf, &b.samples.x[6][..]);
    let dt = b.period() / n as f64;
    for k in [0usize, 17, 1234, n - 1] {
        let t = k as f64 * dt;
        assert!(
            (b.flow_at(FlowSite::DescendingAorta, t + 5.0 * b.period()) - f[k]).abs()
                < 1e-6 * f[k].abs().max(1.0)
        );
        let mid = b.flow_at(FlowSite::Carotid, t + 0.5 * dt);
        assert!((mid - 0.5 * (lcf[k] + lcf[k + 1])).abs() < 1e-9);
    }
}

#[test]
fn bad_parameters_are_rejected_naming_the_field() {
    let bad = [
        (with(|p| p.r_s = -1.0), "r_s"),
        (with(|p| p.c_lc = 0.0), "c_lc"),
        (with(|p| p.hr = 0.0), "hr"),
        (with(|p| p.delta = 0.0), "delta"),
        (with(|p| p.l = f64::NAN), "l"),
    ];
    for (p, field) in bad {
        match settled_beat(&p, &CvsNumerics::default()) {
            Err(flagellum_core::Error::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {:?}", other.map(|b| b.indices)),
        }
    }
}
