//! Oracles for the swivel-pulley and point-anchor kinematics (`docs/kinematics.md`).
//!
//! - (a) the published wrap-beyond-pi oracle (beta = 3.3419 rad, l = 0.298247 m);
//! - (b) agreement with a brute-force search for the tangent point, which shares none
//!   of the library's closed form (no `psi` formula, no `atan2`): the pulley plane is the
//!   plane of the swivel axis and the anchor, the exit point is found on the pulley
//!   circle by a dense scan plus bisection of the tangency condition, on the branch
//!   where the cable, having entered at D travelling along `k`, leaves towards A;
//! - (c) internal consistency of every `CableState` field, the conventions' closed
//!   forms, and the behaviour under a rotation of the anchor about the swivel axis;
//! - (d) the point anchor as the `r -> 0` limit of the pulley;
//! - (e) undefined geometry (on the swivel axis, inside the pulley circle, non-finite,
//!   zero length) gives the typed errors, and no input near the pulley gives NaN.
//!
//! Random scenes: a pulley with a random right-handed frame (any orientation), entry
//! point D in a 10 m cube, radius 5 mm to 0.2 m, and an anchor at swivel angle
//! sigma in (-pi, pi], distance s from the axis log-uniform in 1 mm to 5 m, axial offset
//! h in +-5 m, at least 1.2 r from the pulley centre. That covers wraps from near 0 to
//! near 2 pi.

use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use sheave::model::cable::AXIS_EPS;
use sheave::model::{CableState, GeometryError, PointAnchor, PoseFrame, SwivelPulley};
use sheave::prelude::*;
use std::f64::consts::PI;

/// Relative tolerance of the brute-force comparison (assumed: 1e-9).
const REL: f64 = 1e-9;

fn robot(file: &str) -> Robot {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    Robot::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn oracle_pulley() -> SwivelPulley {
    SwivelPulley {
        d: Vector3::zeros(),
        i: Vector3::x(),
        j: Vector3::y(),
        k: Vector3::z(),
        r: 0.03,
    }
}

/// The exit point found by brute force.
#[derive(Debug)]
struct Tangent {
    /// Arc angle from D to B in the direction of travel (rad): the wrap angle.
    theta: f64,
    /// Exit point B.
    b: Vector3<f64>,
    /// Pulley centre.
    c: Vector3<f64>,
    /// Cable direction at B, towards A.
    t: Vector3<f64>,
    /// `r theta + |a - b|`.
    length: f64,
}

/// Brute-force tangent point. The pulley turns about `k` until its plane holds A, so
/// the plane is spanned by `k` and the unit radial direction `u` of `a - d`; the
/// centre is `c = d + r u`. Points of the circle are parametrised by the arc angle
/// `theta` from D in the direction of travel: the cable arrives at D travelling along
/// `k`, so `n(theta) = -cos(theta) u + sin(theta) k` (D at `theta = 0`, where
/// `dn/dtheta = k`) and the travel direction is `t(theta) = sin(theta) u + cos(theta) k`.
/// B is where the radius is perpendicular to `a - B`, i.e. `g(theta) = (a - c).n - r = 0`,
/// on the branch where the cable runs on towards A: `(a - B).t > 0`.
fn brute_force(p: &SwivelPulley, a: &Vector3<f64>) -> Tangent {
    let rho = a - p.d;
    let radial = rho - p.k * p.k.dot(&rho);
    let u = radial.normalize();
    let c = p.d + u * p.r;
    let n = |th: f64| -u * th.cos() + p.k * th.sin();
    let t = |th: f64| u * th.sin() + p.k * th.cos();
    let g = |th: f64| (a - c).dot(&n(th)) - p.r;
    // Dense scan for sign changes of g over the whole turn. g(0) = g(2 pi) = -s < 0.
    const N: usize = 8192;
    let step = 2.0 * PI / N as f64;
    let mut roots = Vec::new();
    for m in 0..N {
        let (lo, hi) = (m as f64 * step, (m + 1) as f64 * step);
        let (glo, ghi) = (g(lo), g(hi));
        if glo.signum() == ghi.signum() {
            continue;
        }
        // Bisection to the last bit.
        let (mut lo, mut hi, up) = (lo, hi, glo < 0.0);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if (g(mid) < 0.0) == up {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        roots.push(0.5 * (lo + hi));
    }
    assert_eq!(
        roots.len(),
        2,
        "a point outside the circle has two tangent points"
    );
    let on_branch: Vec<f64> = roots
        .into_iter()
        .filter(|&th| (a - (c + n(th) * p.r)).dot(&t(th)) > 0.0)
        .collect();
    assert_eq!(
        on_branch.len(),
        1,
        "exactly one tangent point lies on the travel branch"
    );
    let theta = on_branch[0];
    let b = c + n(theta) * p.r;
    Tangent {
        theta,
        b,
        c,
        t: t(theta),
        length: p.r * theta + (a - b).norm(),
    }
}

/// A random pulley and platform-anchor point (see the module docs).
#[derive(Clone, Debug)]
struct Scene {
    pulley: SwivelPulley,
    a: Vector3<f64>,
    sigma: f64,
    s: f64,
    h: f64,
}

fn pulley_strategy() -> impl Strategy<Value = SwivelPulley> {
    (
        proptest::array::uniform3(-5.0f64..5.0),
        proptest::array::uniform3(-PI..PI),
        0.005f64..0.2,
    )
        .prop_map(|(d, axis_angle, r)| {
            let rot = Rotation3::from_scaled_axis(Vector3::from(axis_angle));
            let m = rot.matrix();
            SwivelPulley {
                d: Vector3::from(d),
                i: m.column(0).into(),
                j: m.column(1).into(),
                k: m.column(2).into(),
                r,
            }
        })
}

fn scene_strategy() -> impl Strategy<Value = Scene> {
    (pulley_strategy(), -PI..PI, -3.0f64..0.7, -5.0f64..5.0)
        .prop_map(|(pulley, sigma, log_s, h)| {
            let s = 10f64.powf(log_s);
            let p = &pulley;
            let a = p.d + (p.i * sigma.cos() + p.j * sigma.sin()) * s + p.k * h;
            Scene {
                pulley,
                a,
                sigma,
                s,
                h,
            }
        })
        .prop_filter("anchor at least 1.2 r from the pulley centre", |sc| {
            let r = sc.pulley.r;
            (sc.s - r).powi(2) + sc.h.powi(2) > (1.2 * r).powi(2)
        })
}

fn all_finite(st: &CableState) -> bool {
    let v = [
        st.length,
        st.straight_length,
        st.wrap_angle,
        st.tangency_angle,
        st.swivel_angle.unwrap_or(0.0),
    ];
    let w = [
        st.exit_point,
        st.direction,
        st.center,
        st.length_gradient,
        st.straight_gradient,
        st.swivel_gradient,
    ];
    v.iter().all(|x| x.is_finite()) && w.iter().all(|x| x.iter().all(|c| c.is_finite()))
}

// ---- (a) the wrap-beyond-pi oracle ----

#[test]
fn a_wrap_beyond_pi() {
    let p = oracle_pulley();
    let a = Vector3::new(0.02, 0.0, -0.2);
    let st = p.evaluate(&a, 1).unwrap();
    // The published oracle: beta = 3.3419 rad (4 decimals), l = 0.298247 m (6 decimals, truncated;
    // the exact value is 0.29824786...).
    assert!(st.wrap_angle > PI, "a wrap beyond pi: {}", st.wrap_angle);
    assert!(
        (st.wrap_angle - 3.3419).abs() < 5e-5,
        "beta = {}",
        st.wrap_angle
    );
    assert!(
        st.length >= 0.298247 && st.length < 0.298248,
        "l = {}",
        st.length
    );
    // Closed form by hand: s = 0.02, h = -0.2, h/s = -10,
    // psi = 2 atan(-10 + sqrt(100 + 1 - 3)), |a - b| = sqrt(0.04 + 0.0001 - 0.0009).
    let psi = 2.0 * (-10.0 + 98f64.sqrt()).atan();
    let straight = 0.0392f64.sqrt();
    assert!((st.wrap_angle - (PI - psi)).abs() < 1e-14);
    assert!((st.straight_length - straight).abs() < 1e-15);
    assert!((st.length - (0.03 * (PI - psi) + straight)).abs() < 1e-15);
    // The brute-force tangent point agrees, and lies just below the far side of the
    // pulley (x > 0.03, z < 0): past the half turn.
    let bf = brute_force(&p, &a);
    assert!((bf.theta - st.wrap_angle).abs() < 1e-12);
    assert!(
        (bf.length - st.length).abs() < 1e-13,
        "{} vs {}",
        bf.length,
        st.length
    );
    assert!((bf.b - st.exit_point).norm() < 1e-13);
    assert!(
        st.exit_point.x > 0.03 && st.exit_point.z < 0.0,
        "{}",
        st.exit_point
    );
    assert_eq!(st.swivel_angle, Some(0.0));
    println!(
        "oracle: beta = {:.10} rad, l = {:.10} m",
        st.wrap_angle, st.length
    );
}

/// A wrap of exactly a half turn, and quarter turns, by construction.
#[test]
fn a_wrap_landmarks() {
    let p = oracle_pulley();
    let r = p.r;
    // Straight below the far side (x = 2r): the cable goes over the top and down,
    // beta = pi exactly, |a - b| = depth.
    let st = p.evaluate(&Vector3::new(2.0 * r, 0.0, -0.5), 1).unwrap();
    assert!((st.wrap_angle - PI).abs() < 1e-12, "{}", st.wrap_angle);
    assert!((st.exit_point - Vector3::new(2.0 * r, 0.0, 0.0)).norm() < 1e-12);
    assert!((st.length - (PI * r + 0.5)).abs() < 1e-12);
    // Level with the centre, far out along u: a quarter turn, leaving at the top.
    // B = c + r k = (r, 0, r), t = u = x: A = B + 0.7 x.
    let st = p.evaluate(&Vector3::new(r + 0.7, 0.0, r), 1).unwrap();
    assert!(
        (st.wrap_angle - PI / 2.0).abs() < 1e-12,
        "{}",
        st.wrap_angle
    );
    assert!((st.exit_point - Vector3::new(r, 0.0, r)).norm() < 1e-12);
    assert!((st.straight_length - 0.7).abs() < 1e-12);
    // Straight above D: no wrap at all in the limit.
    let st = p.evaluate(&Vector3::new(1e-4, 0.0, 2.0), 1).unwrap();
    assert!(st.wrap_angle.abs() < 1e-4, "{}", st.wrap_angle);
}

// ---- (b) brute force, (c) consistency ----

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// (b) The closed form matches the brute-force tangent point within 1e-9 relative.
    #[test]
    fn b_matches_brute_force_tangent_point(sc in scene_strategy()) {
        let p = &sc.pulley;
        let st = p.evaluate(&sc.a, 7).expect("outside the pulley");
        let bf = brute_force(p, &sc.a);
        let scale = (sc.a - p.d).norm();
        prop_assert!((st.exit_point - bf.b).norm() <= REL * scale,
            "B: lib {} brute force {} (|dB| = {:.3e}, scale {scale})", st.exit_point, bf.b, (st.exit_point - bf.b).norm());
        prop_assert!((st.length - bf.length).abs() <= REL * bf.length,
            "l: lib {} brute force {}", st.length, bf.length);
        prop_assert!((st.wrap_angle - bf.theta).abs() <= REL * bf.theta.max(1.0),
            "beta: lib {} brute force {}", st.wrap_angle, bf.theta);
        prop_assert!((st.center - bf.c).norm() <= REL * scale);
        prop_assert!((st.direction - bf.t).norm() <= REL, "t: lib {} brute force {}", st.direction, bf.t);
        // sigma from the rounded coordinates of A: an error of ~eps |a| in rho turns into
        // ~eps |a| / s in the angle.
        let sigma_tol = 1e-14 * (p.d.norm() + scale) / sc.s;
        prop_assert!(wrap_angle(st.swivel_angle.unwrap() - sc.sigma).abs() <= sigma_tol,
            "sigma: lib {} generated {}", st.swivel_angle.unwrap(), sc.sigma);
    }

    /// (c) Every field of the state agrees with every other and with the conventions.
    #[test]
    fn c_state_is_consistent(sc in scene_strategy(), alpha in -PI..PI) {
        let p = &sc.pulley;
        let a = sc.a;
        let st = p.evaluate(&a, 1).unwrap();
        // Rounding works on absolute coordinates, so the scale includes |d|.
        let scale = p.d.norm() + (a - p.d).norm() + p.r;
        let tol = 1e-12 * scale;
        let sigma_tol = 1e-14 * scale / sc.s;
        prop_assert!(all_finite(&st));
        // |a - b| = straight_length; t = (a - b) / |a - b|.
        let ab = a - st.exit_point;
        prop_assert!((ab.norm() - st.straight_length).abs() <= 10.0 * tol, "{} vs {}", ab.norm(), st.straight_length);
        prop_assert!((ab / ab.norm() - st.direction).norm() <= 1e-12 * scale / ab.norm().min(1.0) + 1e-13);
        prop_assert!((st.direction.norm() - 1.0).abs() <= 1e-14);
        // B on the circle about c = d + r u in the pulley plane; the cable tangent there.
        let cb = st.exit_point - st.center;
        prop_assert!((cb.norm() - p.r).abs() <= tol);
        prop_assert!(cb.dot(&st.direction).abs() <= tol, "radius . t = {}", cb.dot(&st.direction));
        let cd = st.center - p.d;
        prop_assert!((cd.norm() - p.r).abs() <= tol && cd.dot(&p.k).abs() <= tol);
        // A, B, D, C and the axis are coplanar.
        let normal = (a - p.d).cross(&p.k);
        prop_assert!(normal.dot(&(st.exit_point - p.d)).abs() <= tol * scale);
        prop_assert!(normal.dot(&cd).abs() <= tol * scale);
        // l = r beta + |a - b| = r beta + sqrt(h^2 + (s - r)^2 - r^2) (Eq. 2).
        let eq2 = (sc.h * sc.h + (sc.s - p.r).powi(2) - p.r * p.r).sqrt();
        prop_assert!((st.length - (p.r * st.wrap_angle + st.straight_length)).abs() <= tol);
        prop_assert!((st.straight_length - eq2).abs() <= 10.0 * tol, "{} vs {eq2}", st.straight_length);
        prop_assert!((st.wrap_angle - (PI - st.tangency_angle)).abs() <= 1e-15);
        prop_assert!(st.wrap_angle > 0.0 && st.wrap_angle < 2.0 * PI);
        // Gradients as docs/kinematics.md states them.
        let sigma = st.swivel_angle.unwrap();
        prop_assert_eq!(st.length_gradient, st.direction);
        let ds = (p.j * sigma.cos() - p.i * sigma.sin()) / sc.s;
        prop_assert!((st.swivel_gradient - ds).norm() <= sigma_tol * ds.norm());
        // The swivel angle of the anchor rotated about the axis by alpha is sigma + alpha;
        // lengths and wrap are unchanged; B turns with it.
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(p.k), alpha);
        let a_rot = p.d + rot * (a - p.d);
        let sr = p.evaluate(&a_rot, 1).unwrap();
        prop_assert!(wrap_angle(sr.swivel_angle.unwrap() - (sigma + alpha)).abs() <= 10.0 * sigma_tol,
            "sigma {} + alpha {} vs {}", sigma, alpha, sr.swivel_angle.unwrap());
        prop_assert!((sr.length - st.length).abs() <= 10.0 * tol);
        prop_assert!((sr.straight_length - st.straight_length).abs() <= 10.0 * tol);
        prop_assert!((sr.wrap_angle - st.wrap_angle).abs() <= 1e-11);
        prop_assert!((sr.exit_point - (p.d + rot * (st.exit_point - p.d))).norm() <= 10.0 * tol);
    }

    /// (d) A pulley of radius 1e-9 m is the point anchor at D, up to O(r).
    #[test]
    fn d_point_anchor_is_the_zero_radius_limit(sc in scene_strategy()) {
        let point = PointAnchor { position: sc.pulley.d };
        let pt = point.evaluate(&sc.a, 1).unwrap();
        let dist = (sc.a - sc.pulley.d).norm();
        // Rounding of absolute coordinates.
        let round = 1e-14 * (sc.pulley.d.norm() + dist);
        prop_assert!((pt.length - dist).abs() <= 1e-15 * dist);
        prop_assert_eq!(pt.swivel_angle, None);
        prop_assert_eq!(pt.wrap_angle, 0.0);
        prop_assert_eq!(pt.exit_point, sc.pulley.d);
        for r in [1e-3, 1e-6, 1e-9] {
            // Scenes with the anchor within a few r of D are not in the limit regime.
            if dist < 100.0 * r {
                continue;
            }
            let tiny = SwivelPulley { r, ..sc.pulley };
            let st = tiny.evaluate(&sc.a, 1).unwrap();
            // l = r beta + sqrt(|a - d|^2 - 2 r s) = |a - d| + r (beta - s/|a - d|) + O(r^2).
            let bound = (2.0 * PI + 1.0) * r + round;
            prop_assert!((st.length - pt.length).abs() <= bound, "r = {r}: {} vs {}", st.length, pt.length);
            // B is within 2 r of D, so t and the gradients turn by at most ~2 r / |a - d|.
            let turn = 4.0 * r / dist + round / dist;
            prop_assert!((st.straight_length - pt.straight_length).abs() <= 2.0 * r + round);
            prop_assert!((st.exit_point - pt.exit_point).norm() <= 2.0 * r + round);
            prop_assert!((st.direction - pt.direction).norm() <= turn);
            prop_assert!((st.length_gradient - pt.length_gradient).norm() <= turn);
            prop_assert!((st.straight_gradient - pt.straight_gradient).norm() <= turn);
        }
    }

    /// (e) Anywhere near the pulley (on and off the axis, inside, on and outside the
    /// circle), `evaluate` returns a typed error or a state that is finite throughout.
    #[test]
    fn e_never_nan_near_the_pulley(
        p in pulley_strategy(),
        sigma in -PI..PI,
        s_frac in prop_oneof![Just(0.0), Just(1e-9), 0.0f64..3.0],
        h_frac in prop_oneof![Just(0.0), -2.0f64..2.0],
        on_circle in any::<bool>(),
        theta in 0.0..2.0 * PI,
    ) {
        let u = p.i * sigma.cos() + p.j * sigma.sin();
        let a = if on_circle {
            // Exactly on the circle, up to rounding: the boundary of "inside".
            p.d + u * p.r + (-u * theta.cos() + p.k * theta.sin()) * p.r
        } else {
            p.d + u * (s_frac * p.r) + p.k * (h_frac * p.r)
        };
        let rho = a - p.d;
        let s = (rho - p.k * p.k.dot(&rho)).norm();
        let dc = (a - (p.d + u * p.r)).norm();
        match p.evaluate(&a, 3) {
            Ok(st) => {
                prop_assert!(all_finite(&st), "NaN or infinity at a = {a}: {st:?}");
                prop_assert!(s >= AXIS_EPS * (1.0 - 1e-9), "on the axis but Ok: s = {s}");
                prop_assert!(dc >= p.r * (1.0 - 1e-12), "inside the circle but Ok: |a - c| = {dc}, r = {}", p.r);
                prop_assert!(st.wrap_angle >= 0.0 && st.wrap_angle <= 2.0 * PI);
            }
            Err(GeometryError::OnSwivelAxis { cable, s: es }) => {
                prop_assert_eq!(cable, 3);
                prop_assert!(es.is_finite() && es < AXIS_EPS);
                prop_assert!(s < AXIS_EPS * (1.0 + 1e-9));
            }
            Err(GeometryError::InsidePulley { cable, gap }) => {
                prop_assert_eq!(cable, 3);
                prop_assert!(gap.is_finite() && gap <= 0.0);
                prop_assert!(dc <= p.r * (1.0 + 1e-12), "outside the circle but InsidePulley: |a - c| = {dc}, r = {}", p.r);
            }
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }
}

// ---- (e) undefined geometry, by construction ----

#[test]
fn e_on_the_swivel_axis() {
    let p = oracle_pulley();
    for h in [-3.0, -0.5, 0.0, 0.01, 2.0] {
        for off in [0.0, 0.4 * AXIS_EPS] {
            let a = Vector3::new(off, 0.0, h);
            match p.evaluate(&a, 4) {
                Err(GeometryError::OnSwivelAxis { cable: 4, s }) => {
                    assert!(s.is_finite() && s < AXIS_EPS)
                }
                other => panic!("a = {a}: expected OnSwivelAxis, got {other:?}"),
            }
        }
    }
    let e = p.evaluate(&Vector3::new(0.0, 0.0, 1.0), 4).unwrap_err();
    assert!(
        e.to_string().contains("cable 4") && e.to_string().contains("swivel axis"),
        "{e}"
    );
}

#[test]
fn e_inside_the_pulley() {
    let p = oracle_pulley();
    let c = Vector3::new(p.r, 0.0, 0.0);
    for frac in [0.0, 0.3, 0.9, 0.999] {
        for th in [0.0f64, 1.0, 2.5, 4.0, 5.5] {
            let a = c + (Vector3::new(-th.cos(), 0.0, th.sin())) * (frac * p.r);
            if a.x.abs() < AXIS_EPS {
                continue;
            }
            match p.evaluate(&a, 2) {
                Err(GeometryError::InsidePulley { cable: 2, gap }) => assert!(gap <= 0.0, "{gap}"),
                other => panic!("a = {a}: expected InsidePulley, got {other:?}"),
            }
        }
    }
    let e = p.evaluate(&c, 2).unwrap_err();
    assert!(e.to_string().contains("inside the pulley"), "{e}");
}

#[test]
fn e_non_finite_and_zero_length() {
    let p = oracle_pulley();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for a in [
            Vector3::new(bad, 0.0, 0.1),
            Vector3::new(0.1, bad, 0.1),
            Vector3::new(0.1, 0.0, bad),
        ] {
            assert!(
                matches!(
                    p.evaluate(&a, 1),
                    Err(GeometryError::NonFinite { cable: 1 })
                ),
                "{a}"
            );
            let pt = PointAnchor {
                position: Vector3::zeros(),
            };
            assert!(
                matches!(
                    pt.evaluate(&a, 1),
                    Err(GeometryError::NonFinite { cable: 1 })
                ),
                "{a}"
            );
        }
    }
    let pt = PointAnchor {
        position: Vector3::new(1.0, 2.0, 3.0),
    };
    assert!(matches!(
        pt.evaluate(&Vector3::new(1.0, 2.0, 3.0), 5),
        Err(GeometryError::ZeroLength { cable: 5 })
    ));
}

/// Undefined geometry at a robot pose: the kinematics, the channels, inverse
/// kinematics and the solver all report it, typed, without NaN.
#[test]
fn e_undefined_at_a_robot_pose() {
    let irma = robot("irma4u.toml");
    let c1 = &irma.cables()[0];
    let sheave::model::FrameAnchor::SwivelPulley(p) = c1.anchor else {
        panic!("IRMA4U has pulleys")
    };
    // Put cable 1's platform anchor on its swivel axis, 0.3 m past D, platform level.
    let target = p.d + p.k * 0.3;
    let pos = target - c1.platform_anchor;
    let x = Pose::new(pos.x, pos.y, pos.z, 0.0, 0.0, 0.0).to_vector();
    let frame = PoseFrame::new(&x);
    assert!((frame.point(&c1.platform_anchor).0 - target).norm() < 1e-12);
    assert!(matches!(
        c1.length_and_jacobian(&x),
        Err(GeometryError::OnSwivelAxis { cable: 1, .. })
    ));
    assert!(matches!(
        c1.swivel_and_jacobian(&x),
        Err(GeometryError::OnSwivelAxis { cable: 1, .. })
    ));
    assert!(matches!(
        c1.straight_and_jacobian(&x),
        Err(GeometryError::OnSwivelAxis { cable: 1, .. })
    ));
    assert!(matches!(
        c1.wrap_and_jacobian(&x),
        Err(GeometryError::OnSwivelAxis { cable: 1, .. })
    ));
    assert!(matches!(
        irma.inverse_kinematics(&Pose::from_vector(&x)),
        Err(GeometryError::OnSwivelAxis { cable: 1, .. })
    ));
    let mut cache = vec![None; irma.cable_count()];
    let mut ctx = EvalContext::new(&irma, &x, &mut cache);
    assert!(matches!(
        CableLength { cable: 1 }.predict(&mut ctx),
        Err(EvalError::Geometry(GeometryError::OnSwivelAxis {
            cable: 1,
            ..
        }))
    ));
    assert!(matches!(
        SwivelAngle { cable: 1 }.predict(&mut ctx),
        Err(EvalError::Geometry(GeometryError::OnSwivelAxis {
            cable: 1,
            ..
        }))
    ));
    // The other cables are fine there.
    assert!(CableLength { cable: 3 }.predict(&mut ctx).is_ok());

    // Inside cable 1's pulley: the anchor at the pulley centre (sigma = 0 side).
    let centre = p.d + p.i * p.r;
    let pos = centre - c1.platform_anchor;
    let x = Pose::new(pos.x, pos.y, pos.z, 0.0, 0.0, 0.0).to_vector();
    assert!(matches!(
        c1.length_and_jacobian(&x),
        Err(GeometryError::InsidePulley { cable: 1, .. })
    ));

    // The solver started there stops with a typed status and a finite pose.
    let set = ChannelSet::load(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/irma4u-constant.toml"
        ),
        &irma,
    )
    .unwrap();
    let est = Estimator::new(irma.clone(), set);
    let z = [1.0; 11];
    let report = est.solve_one(&z, &[1.0; 11], &[1e-9; 11], &x);
    assert_eq!(report.status, Status::GeometryUndefined);
    assert!(report.pose.iter().all(|v| v.is_finite()));

    // RoboCrane: platform anchor on a point anchor.
    let crane = robot("robocrane.toml");
    let c = &crane.cables()[0];
    let pos = c.anchor.entry_point() - c.platform_anchor;
    let x = Pose::new(pos.x, pos.y, pos.z, 0.0, 0.0, 0.0).to_vector();
    assert!(matches!(
        c.length_and_jacobian(&x),
        Err(GeometryError::ZeroLength { cable: 1 })
    ));
}

/// Regression for a library bug (reported to the lead): just outside the pulley circle
/// `evaluate` accepted the point (`gap = h^2 + (s - r)^2 - r^2 > 0`) but computed the
/// tangency angle from `sqrt((h/s)^2 + 1 - 2 r/s)`, the same quantity `gap / s^2`
/// rounded differently, which came out negative: NaN length, wrap angle, exit point
/// and direction. Here: gap = 1.08e-19 m^2, root argument -8.9e-16.
#[test]
fn e_just_outside_the_circle_is_not_nan() {
    let p = oracle_pulley();
    let a = Vector3::new(0.014385356095413247, 0.0, 0.025616067140233525);
    match p.evaluate(&a, 1) {
        Ok(st) => {
            assert!(all_finite(&st), "NaN just outside the circle: {st:?}");
            // A is (up to 1e-18 m) on the circle at arc angle 1.0234 rad from D, so it
            // is its own tangent point.
            assert!(
                (st.wrap_angle - 1.0233738069068752).abs() < 1e-6,
                "{}",
                st.wrap_angle
            );
        }
        Err(e) => assert!(matches!(e, GeometryError::InsidePulley { .. }), "{e:?}"),
    }
    // The whole circle, densely: no NaN anywhere on the boundary.
    let mut nan = 0;
    for m in 0..100_000 {
        let th = 2.0 * PI * (m as f64 + 0.5) / 100_000.0;
        let a = Vector3::new(p.r - p.r * th.cos(), 0.0, p.r * th.sin());
        if let Ok(st) = p.evaluate(&a, 1) {
            nan += usize::from(!all_finite(&st));
        }
    }
    assert_eq!(nan, 0, "points of the pulley circle evaluated to NaN");
}
