//! Each effect changes the channels it claims and no other, with magnitudes checked
//! by hand where the effect is a pure sensor effect; datasets are deterministic.

use sheave_model::{PoseVector, Robot, TensionLaw, rotation_rpy, rpy_from_rotation};
use sheave_sim::effects::*;
use sheave_sim::envelope::Envelope;
use sheave_sim::{Dataset, Effect, Layout, Sample, Scenario, Simulator, Step, Truth};
use std::collections::BTreeSet;

fn robot(name: &str) -> Robot {
    Robot::load(format!(
        "{}/../../robots/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// 40 steps along a short line near the home pose, 0.1 s apart.
fn steps(r: &Robot) -> Vec<Step> {
    let h = r.home().to_vector();
    (0..40)
        .map(|k| Step {
            t: 0.1 * k as f64,
            pose: h + PoseVector::new(
                0.002 * k as f64,
                -0.001 * k as f64,
                0.0005 * k as f64,
                0.0,
                0.0,
                0.0,
            ),
            segment: k / 10,
            record: true,
        })
        .collect()
}

/// A simulated dataset with its rows read back as the simulator's samples.
struct Run {
    ds: Dataset,
    layout: Layout,
    rows: Vec<Sample>,
    columns: Vec<String>,
}

impl Run {
    fn new(r: &Robot, ds: Dataset) -> Run {
        let layout = Layout::new(r);
        let rows = (0..ds.len()).map(|k| layout.sample(&ds, k)).collect();
        let columns = ds.columns().to_vec();
        assert_eq!(columns, layout.columns());
        Run {
            ds,
            layout,
            rows,
            columns,
        }
    }
    fn values(&self, s: &Sample) -> Vec<Option<f64>> {
        self.layout.values(s)
    }
    fn write_csv(&self, w: &mut Vec<u8>) -> std::io::Result<()> {
        self.ds.write_csv(w)
    }
}

fn simulate(r: &Robot, effects: Vec<Box<dyn Effect>>, seed: u64) -> Run {
    let s = Scenario::from_effects("test", effects);
    let mut sim = Simulator::new(r, &s, seed).unwrap();
    Run::new(r, sim.run(&steps(r), "test", &mut |_, _| {}).unwrap())
}

/// Columns whose values differ between two datasets (by more than `tol`).
fn changed(a: &Run, b: &Run, tol: f64) -> BTreeSet<String> {
    assert_eq!(a.columns, b.columns);
    let mut out = BTreeSet::new();
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (k, (x, y)) in a.values(ra).iter().zip(b.values(rb)).enumerate() {
            let d = match (x, y) {
                (Some(x), Some(y)) => (x - y).abs() > tol,
                (None, None) => false,
                _ => true,
            };
            if d {
                out.insert(a.columns[k].clone());
            }
        }
    }
    out
}

fn check(r: &Robot, e: Box<dyn Effect>) {
    check_on(r, Vec::new, e)
}

/// Compares `base + e` against `base`.
fn check_on(r: &Robot, base: impl Fn() -> Vec<Box<dyn Effect>>, e: Box<dyn Effect>) {
    let nominal = simulate(r, base(), 7);
    let claimed: BTreeSet<String> = e.signals(r).iter().map(|c| c.column()).collect();
    let name = e.typetag_name().to_string();
    let mut with = base();
    with.push(e);
    let ds = simulate(r, with, 7);
    let ch = changed(&nominal, &ds, 1e-12);
    let unclaimed: Vec<&String> = ch.iter().filter(|c| !claimed.contains(*c)).collect();
    assert!(
        unclaimed.is_empty(),
        "{name} changed unclaimed columns {unclaimed:?}"
    );
    assert!(!ch.is_empty(), "{name} changed nothing");
    assert!(
        ch.iter()
            .all(|c| !c.starts_with("cmd_") && c != "t" && c != "segment"),
        "{name}: {ch:?}"
    );
}

#[test]
fn nominal_matches_simple_model_exactly() {
    let r = robot("irma4u");
    let ds = simulate(&r, vec![], 1);
    for row in &ds.rows {
        let cmd = PoseVector::from_row_slice(&row.command.unwrap());
        let gt = PoseVector::from_row_slice(&row.truth.unwrap());
        assert!((cmd - gt).norm() < 1e-9, "{cmd:?} vs {gt:?}");
        let l = r
            .cable_lengths(&sheave_model::Pose::from_vector(&cmd))
            .unwrap();
        for (k, v) in row.lengths.iter().enumerate() {
            assert!((v.unwrap() - l[k]).abs() < 1e-12);
        }
        let a = row.ahrs.unwrap();
        assert!(
            (a[0] - gt[3]).abs() < 1e-12
                && (a[1] - gt[4]).abs() < 1e-12
                && (a[2] - gt[5]).abs() < 1e-12
        );
    }
}

#[test]
fn every_effect_changes_only_its_channels() {
    let r = robot("irma4u");
    let n = 4;
    let effects: Vec<Box<dyn Effect>> = vec![
        Box::new(Elasticity {
            stiffness: vec![1e5; n],
            toe_strain: None,
            toe_tension: None,
        }),
        Box::new(Sag {
            weight_per_length: vec![0.3; n],
        }),
        Box::new(TransmissionRatio {
            errors: vec![0.014, 0.0, 0.0, 0.0],
            in_drive: false,
        }),
        Box::new(TransmissionRatio {
            errors: vec![0.0, 0.02, 0.0, 0.0],
            in_drive: true,
        }),
        Box::new(HomingOffset {
            offsets: vec![0.0, 0.0, 1e-3, 0.0],
            in_drive: false,
        }),
        Box::new(FrameAnchorError {
            offsets: vec![[1e-3, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]],
        }),
        Box::new(PlatformAnchorError {
            offsets: vec![[0.0; 3], [0.0, 1e-3, 0.0], [0.0; 3], [0.0; 3]],
        }),
        Box::new(PulleyRadiusError {
            errors: vec![0.0, 0.0, 1e-3, 0.0],
        }),
        Box::new(SwivelOffset {
            offsets: vec![0.0, 0.01, 0.0, 0.0],
        }),
        Box::new(SwivelFriction {
            envelopes: vec![Envelope(TensionLaw::Constant { std: 1e-3 }); n],
        }),
        Box::new(AhrsMisalignment {
            rpy: [0.01, 0.0, 0.02],
        }),
        Box::new(AhrsBias {
            bias: [0.0, 0.005, 0.0],
        }),
        Box::new(AhrsNoise {
            correlation_time: None,
            std: [0.005, 0.003, 0.006],
        }),
        Box::new(YawDrift {
            rate: 1e-3,
            random_walk: 0.0,
        }),
        Box::new(LoadCellOffset {
            offsets: vec![0.0, 0.0, 0.0, 1.5],
        }),
        Box::new(LoadCellGain {
            errors: vec![0.01, 0.0, 0.0, 0.0],
        }),
        Box::new(LoadCellNoise { std: vec![2.5; n] }),
        Box::new(TrackerNoise {
            position_std: 1e-4,
            rotation_std: 0.0,
        }),
        Box::new(Creep {
            compliance: vec![1e-6; n],
            retardation_time: vec![1.0; n],
            start: CreepStart::Relaxed,
        }),
        Box::new(Latency {
            channel: ChannelGroup::Tension,
            delay: 0.25,
        }),
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Swivel,
            envelopes: vec![Envelope(TensionLaw::Inverse { c: 0.16, d: 4.7e-3 }); n],
        }),
        Box::new(Payload {
            mass: 2.0,
            center_of_gravity: [0.0, 0.0, 0.1],
            after_homing: true,
        }),
    ];
    let tags: BTreeSet<&str> = effects.iter().map(|e| e.typetag_name()).collect();
    assert_eq!(tags.len(), 21, "every type tag is exercised");
    for t in TAGS {
        assert!(tags.contains(t), "{t} not exercised");
    }
    for e in effects {
        let physical = e.signals(&r).contains(&Signal::Truth(0));
        if physical && e.typetag_name() != "elasticity" && e.typetag_name() != "payload" {
            // Machine/model mismatches are simulated with elastic cables (`docs/simulator.md`, "Homing and control": with
            // inextensible cables IRMA4U's stiff yaw mode turns a mm into degrees and
            // slack cables): compare elastic+effect against elastic.
            check_on(
                &r,
                || {
                    vec![Box::new(Elasticity {
                        stiffness: vec![1e5; 4],
                        toe_strain: None,
                        toe_tension: None,
                    })]
                },
                e,
            );
        } else {
            check(&r, e);
        }
    }
    // Laser channels (IPAnema 3): tension noise on the lasers changes only them.
    let ip = robot("ipanema3");
    check(
        &ip,
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Laser,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 2.5e-4 }); 8],
        }),
    );
}

#[test]
fn sensor_effects_match_hand_calculations() {
    let r = robot("irma4u");
    let nominal = simulate(&r, vec![], 3);
    // Transmission ratio: l_1 = l_home + 1.014 (l_cmd - l_home).
    let ds = simulate(
        &r,
        vec![Box::new(TransmissionRatio {
            errors: vec![0.014, 0.0, 0.0, 0.0],
            in_drive: false,
        })],
        3,
    );
    let s = Scenario::nominal();
    let home = Simulator::new(&r, &s, 0).unwrap().homing().encoder_lengths[0];
    for (a, b) in nominal.rows.iter().zip(&ds.rows) {
        let (ln, le) = (a.lengths[0].unwrap(), b.lengths[0].unwrap());
        assert!((le - (home + 1.014 * (ln - home))).abs() < 1e-12);
    }
    assert!((ds.rows[39].lengths[0].unwrap() - nominal.rows[39].lengths[0].unwrap()).abs() > 1e-6);
    // AHRS misalignment: the reading is rpy(R R_m).
    let m = [0.01, -0.02, 0.03];
    let ds = simulate(&r, vec![Box::new(AhrsMisalignment { rpy: m })], 3);
    for row in &ds.rows {
        let g = row.truth.unwrap();
        let want =
            rpy_from_rotation(&(rotation_rpy(g[3], g[4], g[5]) * rotation_rpy(m[0], m[1], m[2])));
        let a = row.ahrs.unwrap();
        for k in 0..3 {
            assert!((a[k] - want[k]).abs() < 1e-12);
        }
    }
    // Load cell: (1 + g) tau + offset.
    let ds = simulate(
        &r,
        vec![
            Box::new(LoadCellGain {
                errors: vec![0.0, 0.02, 0.0, 0.0],
            }),
            Box::new(LoadCellOffset {
                offsets: vec![0.0, 1.0, 0.0, 0.0],
            }),
        ],
        3,
    );
    for (a, b) in nominal.rows.iter().zip(&ds.rows) {
        assert!((b.tensions[1].unwrap() - (1.02 * a.tensions[1].unwrap() + 1.0)).abs() < 1e-9);
    }
    // Tension noise: uniform inside the envelope, reaching near its bound.
    let env = Envelope(TensionLaw::Linear {
        a: 9.213e-3,
        b: -3.8e-5,
    });
    let ds = simulate(
        &r,
        vec![Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Length,
            envelopes: vec![env.clone(); 4],
        })],
        3,
    );
    let mut peak: f64 = 0.0;
    for (a, b) in nominal.rows.iter().zip(&ds.rows) {
        for k in 0..4 {
            let e = (b.lengths[k].unwrap() - a.lengths[k].unwrap()).abs();
            let bound = env.eval(a.tensions[k].unwrap());
            assert!(e <= bound + 1e-15);
            peak = peak.max(e / bound);
        }
    }
    assert!(
        peak > 0.9,
        "uniform noise should approach its bound: peak ratio {peak}"
    );
    // Swivel offset moves only cable 2's reading, by exactly the offset.
    let ds = simulate(
        &r,
        vec![Box::new(SwivelOffset {
            offsets: vec![0.0, 0.01, 0.0, 0.0],
        })],
        3,
    );
    for (a, b) in nominal.rows.iter().zip(&ds.rows) {
        assert!((b.swivels[1].unwrap() - a.swivels[1].unwrap() - 0.01).abs() < 1e-12);
    }
}

#[test]
fn same_seed_same_bytes_and_truth_lists_every_effect() {
    let r = robot("irma4u");
    let path = format!(
        "{}/../../models/scenarios/irma4u-all-effects.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Scenario::load(&path).unwrap();
    let st = steps(&r);
    let bytes = |seed| {
        let mut sim = Simulator::new(&r, &s, seed).unwrap();
        let ds = Run::new(&r, sim.run(&st, "t", &mut |_, _| {}).unwrap());
        let mut v = Vec::new();
        ds.write_csv(&mut v).unwrap();
        (v, sim.homing().clone(), ds.rows.len())
    };
    let (a, homing, rows) = bytes(5);
    let (b, _, _) = bytes(5);
    let (c, _, _) = bytes(6);
    assert_eq!(a, b);
    assert_ne!(a, c);
    let text = String::from_utf8(a).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("t,l_1,l_2,l_3,l_4,sigma_1,"), "{header}");
    assert!(header.ends_with("cmd_yaw,payload,segment"), "{header}");
    let truth = Truth {
        robot: r.name().to_string(),
        scenario: s.name.clone(),
        trajectory: "t".into(),
        seed: 5,
        samples: rows,
        homing,
        effect: &s.effects,
    }
    .to_toml()
    .unwrap();
    for t in TAGS {
        assert!(
            truth.contains(&format!("type = \"{t}\"")),
            "truth lacks {t}:\n{truth}"
        );
    }
    // The truth's effect list reads back as a scenario with the same effects.
    let back = Scenario::from_toml_str(
        &format!(
            "name = \"back\"\n{}",
            &truth[truth.find("[[effect]]").unwrap()..]
        ),
        "truth.toml",
    )
    .unwrap();
    assert_eq!(back.effects.len(), s.effects.len());
    assert_eq!(format!("{:?}", back.effects), format!("{:?}", s.effects));
}

#[test]
fn shipped_scenarios_load_and_run() {
    let dir = format!("{}/../../models/scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !name.ends_with(".toml") {
            continue;
        }
        let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
        let r = robot(if name.starts_with("ipanema3") {
            "ipanema3"
        } else {
            "irma4u"
        });
        let mut sim = Simulator::new(&r, &s, 1).unwrap_or_else(|e| panic!("{name}: {e}"));
        sim.run(&steps(&r)[..5], &name, &mut |_, _| {})
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        count += 1;
    }
    assert!(count >= 25, "{count} scenarios");
}

/// Correlated noise: the AHRS Gauss-Markov process keeps its stationary standard
/// deviation and is strongly correlated from one 0.1 s sample to the next; the
/// correlated tension noise stays inside its envelope and reaches it.
#[test]
fn correlated_noise_keeps_its_spread_and_envelope() {
    let r = robot("irma4u");
    let n = r.cable_count();
    let h = r.home().to_vector();
    let steps: Vec<Step> = (0..4000)
        .map(|k| Step {
            t: 0.1 * k as f64,
            pose: h,
            segment: 0,
            record: true,
        })
        .collect();
    let effects: Vec<Box<dyn Effect>> = vec![
        Box::new(AhrsNoise {
            std: [0.005, 0.003, 0.006],
            correlation_time: Some(5.0),
        }),
        Box::new(TensionNoise {
            channel: ChannelGroup::Length,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 2e-3 }); n],
            correlation_time: Some(2.0),
        }),
    ];
    let mut sim = Simulator::new(&r, &Scenario::from_effects("corr", effects), 3).unwrap();
    let ds = Run::new(&r, sim.run(&steps, "corr", &mut |_, _| {}).unwrap());
    let roll: Vec<f64> = ds.rows.iter().map(|s| s.ahrs.unwrap()[0] - h[3]).collect();
    let m = roll.iter().sum::<f64>() / roll.len() as f64;
    let var = roll.iter().map(|x| (x - m).powi(2)).sum::<f64>() / roll.len() as f64;
    let lag1 = roll
        .windows(2)
        .map(|w| (w[0] - m) * (w[1] - m))
        .sum::<f64>()
        / (roll.len() - 1) as f64
        / var;
    // 400 s of a 5 s process: ~80 correlation times, so the sample std is within ~20 %.
    assert!((var.sqrt() - 0.005).abs() < 0.0015, "std {}", var.sqrt());
    // phi = exp(-0.1 / 5) = 0.980.
    assert!((lag1 - 0.980).abs() < 0.01, "lag-1 correlation {lag1}");
    let l0 = ds.rows[0].lengths[0].unwrap() - ds.rows[0].lengths[0].unwrap(); // 0
    let nominal = r
        .cable_lengths(&sheave_model::Pose::from_vector(&h))
        .unwrap()[0];
    let err: Vec<f64> = ds
        .rows
        .iter()
        .map(|s| s.lengths[0].unwrap() - nominal + l0)
        .collect();
    let peak = err.iter().fold(0.0_f64, |a, e| a.max(e.abs()));
    assert!(peak <= 2e-3 + 1e-9, "inside the envelope: {peak}");
    assert!(peak > 1.9e-3, "reaches the envelope: {peak}");
    // Mean change per 0.1 s sample: ~3e-4 m for this process, 1.3e-3 m (2/3 of the
    // envelope) for independent uniform draws.
    let mean_step =
        err.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (err.len() - 1) as f64;
    assert!(mean_step < 5e-4, "smooth in time: mean step {mean_step}");
}

/// An effect whose parameters would replace an earlier instance's is refused, with its
/// place in the file, instead of silently winning while the truth lists both.
#[test]
fn repeated_replacing_effect_is_refused() {
    let r = robot("irma4u");
    let text = "name = \"twice\"\n[[effect]]\ntype = \"elasticity\"\nstiffness = [1e5, 1e5, 1e5, 1e5]\n[[effect]]\ntype = \"elasticity\"\nstiffness = [2e5, 2e5, 2e5, 2e5]\n";
    let sc = Scenario::from_toml_str(text, "twice.toml").unwrap();
    let e = sc.perturbations(&r).unwrap_err().to_string();
    assert!(
        e.contains("appears twice") && e.contains("twice.toml"),
        "{e}"
    );
    // Two tension-noise sources add up, so they may repeat.
    let text = "name = \"two-noises\"\n[[effect]]\ntype = \"tension_noise\"\nchannel = \"length\"\nenvelopes = [{ type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }]\n[[effect]]\ntype = \"tension_noise\"\nchannel = \"swivel\"\nenvelopes = [{ type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }, { type = \"constant\", std = 1e-3 }]\n";
    let sc = Scenario::from_toml_str(text, "two.toml").unwrap();
    assert!(sc.perturbations(&r).is_ok());
}
