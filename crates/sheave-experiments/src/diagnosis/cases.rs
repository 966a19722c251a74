//! The suite's cases: each a robot, the effects simulated on top of the noise (the
//! truth), and what the answer should be. Magnitudes not from a paper or a shipped
//! scenario are marked "assumed".

use sheave_model::TensionLaw;
use sheave_sim::Effect;
use sheave_sim::effects::*;
use sheave_sim::envelope::Envelope;

pub(crate) type Effects = Vec<Box<dyn Effect>>;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Rig {
    Irma4u,
    Ipanema3,
}

/// What the case expects as the answer.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Expect {
    /// Library effects (the case's effects).
    Effects,
    /// Noise only: verdict `none`.
    None,
    /// An effect outside the library.
    Outside,
}

pub(crate) struct Case {
    pub(crate) name: &'static str,
    pub(crate) rig: Rig,
    /// Appended after the noise; the truth the answer is scored against.
    pub(crate) effects: Effects,
    /// Simulate a held-out log with these effects appended as well (not scored).
    pub(crate) holdout_extra: Option<Effects>,
    /// A periodic drum error `l_c += a sin(2 pi l_c / p)` on cable `c` (1-based) added
    /// to the logged lengths after simulation: outside the library.
    pub(crate) drum: Option<(usize, f64, f64)>,
    pub(crate) expect: Expect,
    pub(crate) note: &'static str,
}

pub(crate) fn case(name: &'static str, rig: Rig, effects: Effects, note: &'static str) -> Case {
    Case {
        name,
        rig,
        effects,
        holdout_extra: None,
        drum: None,
        expect: Expect::Effects,
        note,
    }
}

/// `v` at cable `c` (1-based) of `n`, zero elsewhere.
pub(crate) fn one(n: usize, c: usize, v: f64) -> Vec<f64> {
    (0..n).map(|k| if k + 1 == c { v } else { 0.0 }).collect()
}

pub(crate) fn one3(n: usize, c: usize, v: [f64; 3]) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| if k + 1 == c { v } else { [0.0; 3] })
        .collect()
}

pub(crate) fn elastic(n: usize, ea: f64) -> Box<dyn Effect> {
    Box::new(Elasticity {
        stiffness: vec![ea; n],
        toe_strain: None,
        toe_tension: None,
    })
}

/// IPAnema 3's noise: lengths within +-0.5 mm (assumed), lasers within +-0.25 mm
/// (the SICK DL50's repeatability, robots/ipanema3.toml), load cells 0.5 N (assumed).
pub(crate) fn ipanema3_noise(n: usize) -> Effects {
    vec![
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Length,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 5e-4 }); n],
        }),
        Box::new(TensionNoise {
            correlation_time: None,
            channel: ChannelGroup::Laser,
            envelopes: vec![Envelope(TensionLaw::Constant { std: 2.5e-4 }); n],
        }),
        Box::new(LoadCellNoise { std: vec![0.5; n] }),
    ]
}

pub(crate) fn cases(quick: bool) -> Vec<Case> {
    use Rig::*;
    let n = 4;
    let m = 8;
    let mut v = vec![
        Case {
            expect: Expect::None,
            ..case("none", Irma4u, vec![], "base noise only")
        },
        case(
            "transmission_ratio",
            Irma4u,
            vec![Box::new(TransmissionRatio {
                errors: one(n, 2, 0.021),
                in_drive: false,
            })],
            "2.1 % on cable 2 (the Bologna lab's 1.4-2.6 %, models/scenarios/irma4u-transmission-ratio.toml)",
        ),
        case(
            "ahrs_bias",
            Irma4u,
            vec![Box::new(AhrsBias {
                bias: [0.0, 0.01, 0.0],
            })],
            "pitch 0.01 rad (assumed)",
        ),
        Case {
            drum: Some((1, 1e-3, 0.05)),
            expect: Expect::Outside,
            ..case(
                "drum (outside the library)",
                Irma4u,
                vec![],
                "l_1 += 1 mm sin(2 pi l_1 / 0.05 m) added to the log (assumed)",
            )
        },
    ];
    if quick {
        return v;
    }
    v.extend([
        case(
            "homing_offset",
            Irma4u,
            vec![Box::new(HomingOffset {
                offsets: one(n, 1, 2e-3),
                in_drive: false,
            })],
            "2 mm on cable 1 (assumed)",
        ),
        case(
            "frame_anchor",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(FrameAnchorError {
                    offsets: one3(n, 3, [0.0, 3e-3, 0.0]),
                }),
            ],
            "two effects: the robot file's EA 1e5 N (a geometry error needs elastic cables in the simulator) and 3 mm on cable 3 (assumed)",
        ),
        case(
            "platform_anchor",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(PlatformAnchorError {
                    offsets: one3(n, 2, [3e-3, 0.0, 0.0]),
                }),
            ],
            "two effects: EA 1e5 N (robots/irma4u.toml) and 3 mm on cable 2 (assumed)",
        ),
        case(
            "pulley_radius",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(PulleyRadiusError {
                    errors: one(n, 1, 1e-3),
                }),
            ],
            "two effects: EA 1e5 N (robots/irma4u.toml) and 1 mm on cable 1 (assumed)",
        ),
        case(
            "elasticity",
            Irma4u,
            vec![elastic(n, 5e4)],
            "EA 5e4 N, the lower end of robots/irma4u.toml's range",
        ),
        case(
            "swivel_offset",
            Irma4u,
            vec![Box::new(SwivelOffset {
                offsets: one(n, 2, 0.01),
            })],
            "0.01 rad on cable 2 (assumed)",
        ),
        case(
            "ahrs_misalignment",
            Irma4u,
            vec![Box::new(AhrsMisalignment {
                rpy: [0.0, 0.0, 0.02],
            })],
            "0.02 rad yaw (assumed)",
        ),
        case(
            "yaw_drift",
            Irma4u,
            vec![Box::new(YawDrift {
                rate: 1e-4,
                random_walk: 0.0,
            })],
            "1e-4 rad/s (assumed, enlarged: models/scenarios/irma4u-yaw-drift.toml has 1e-6)",
        ),
        case(
            "load_cell_offset (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(LoadCellOffset {
                    offsets: one(n, 1, 10.0),
                }),
            ],
            "two effects: EA 5e4 N and 10 N on cable 1 (assumed, enlarged: the shipped scenario has 1 N); it acts only through the stretch",
        ),
        case(
            "load_cell_gain (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(LoadCellGain {
                    errors: one(n, 3, 0.1),
                }),
            ],
            "two effects: EA 5e4 N and 10 % on cable 3 (assumed, enlarged: the shipped scenario has 1 %)",
        ),
        case(
            "creep (+ elasticity)",
            Irma4u,
            vec![
                elastic(n, 5e4),
                Box::new(Creep {
                    compliance: vec![2e-5; n],
                    retardation_time: vec![1200.0; n],
                    start: CreepStart::Steady,
                }),
            ],
            "two effects: EA 5e4 N and creep 2e-5 1/N, 1200 s (assumed, enlarged: models/scenarios/irma4u-creep.toml has 2e-7 1/N)",
        ),
        case(
            "latency length",
            Irma4u,
            vec![Box::new(Latency {
                channel: ChannelGroup::Length,
                delay: 0.2,
            })],
            "0.2 s, 2 periods (models/scenarios/irma4u-latency.toml)",
        ),
        case(
            "latency truth",
            Irma4u,
            vec![Box::new(Latency {
                channel: ChannelGroup::Truth,
                delay: 0.3,
            })],
            "0.3 s, 3 periods (assumed)",
        ),
        case(
            "transmission_ratio + ahrs_bias",
            Irma4u,
            vec![
                Box::new(TransmissionRatio {
                    errors: one(n, 1, 0.02),
                    in_drive: false,
                }),
                Box::new(AhrsBias {
                    bias: [0.01, 0.0, 0.0],
                }),
            ],
            "2 % on cable 1 and roll 0.01 rad (assumed)",
        ),
        case(
            "frame_anchor + latency truth",
            Irma4u,
            vec![
                elastic(n, 1e5),
                Box::new(FrameAnchorError {
                    offsets: one3(n, 2, [3e-3, 0.0, 0.0]),
                }),
                Box::new(Latency {
                    channel: ChannelGroup::Truth,
                    delay: 0.3,
                }),
            ],
            "three effects: EA 1e5 N (robots/irma4u.toml), 3 mm on cable 2 and 0.3 s (assumed)",
        ),
        Case {
            holdout_extra: Some(vec![Box::new(Payload {
                mass: 5.0,
                center_of_gravity: [0.0; 3],
                after_homing: true,
            })]),
            ..case(
                "elasticity, held out under 5 kg",
                Irma4u,
                vec![elastic(n, 5e4)],
                "EA 5e4 N; training without payload, held-out log with 5 kg added after homing (assumed)",
            )
        },
        case(
            "transmission_ratio",
            Ipanema3,
            vec![Box::new(TransmissionRatio {
                errors: one(m, 3, 0.02),
                in_drive: false,
            })],
            "2 % on cable 3 (assumed, the size of IRMA4U's)",
        ),
        case(
            "frame_anchor",
            Ipanema3,
            vec![
                elastic(m, 8.7e5),
                Box::new(FrameAnchorError {
                    offsets: one3(m, 5, [0.0, 0.0, 3e-3]),
                }),
            ],
            "two effects: EA 8.7e5 N (robots/ipanema3.toml) and 3 mm on cable 5 (assumed)",
        ),
        case(
            "elasticity",
            Ipanema3,
            vec![elastic(m, 8.7e5)],
            "EA 8.7e5 N (robots/ipanema3.toml)",
        ),
    ]);
    v
}
