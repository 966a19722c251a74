//! The pose keys: `actuated` (which coordinates the winches control) and `home`.

use super::Error;
use super::checker::Checker;
use super::limits::{MAX_ANGLE, MAX_COORDINATE};
use super::schema::SArr;
use crate::pose::Pose;
use crate::robot::Coordinate;
use toml::Spanned;

/// An example list of `n` actuated coordinates for the hint of a missing `actuated`
/// (`n < 6`): the translations first, then yaw, then pitch, as IRMA4U lists its four.
fn example(n: usize) -> String {
    const ORDER: [&str; 5] = ["x", "y", "z", "yaw", "pitch"];
    let names: Vec<String> = match n {
        1 => vec!["z".into()],
        2 => vec!["x".into(), "z".into()],
        _ => ORDER[..n.min(5)].iter().map(|s| (*s).to_string()).collect(),
    };
    names
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Actuated coordinates: all six unless under-actuated, where one per cable.
pub(super) fn actuated(
    list: &Option<Spanned<Vec<Spanned<String>>>>,
    n: usize,
    ck: &Checker<'_>,
) -> Result<Vec<Coordinate>, Error> {
    let expected = n.min(6);
    match list {
        None if n >= 6 => Ok(Coordinate::ALL.to_vec()),
        None => Err(ck.err(
            0..0,
            "actuated",
            format!("an under-actuated robot ({n} cables) must list its {n} actuated coordinates"),
            &format!("add e.g. actuated = [{}] with {n} names", example(n)),
        )),
        Some(list) => {
            let mut out: Vec<Coordinate> = Vec::new();
            for s in list.get_ref() {
                let c = Coordinate::parse(s.get_ref()).ok_or_else(|| {
                    ck.err(
                        s.span(),
                        "actuated",
                        format!("`{}` is not a pose coordinate", s.get_ref()),
                        "use x, y, z, roll, pitch or yaw",
                    )
                })?;
                if out.contains(&c) {
                    return Err(ck.err(
                        s.span(),
                        "actuated",
                        format!("`{}` is listed twice", s.get_ref()),
                        "list each coordinate once",
                    ));
                }
                out.push(c);
            }
            if out.len() != expected {
                return Err(ck.err(
                    list.span(),
                    "actuated",
                    format!(
                        "{} actuated coordinates for {n} cables; expected {expected}",
                        out.len()
                    ),
                    &format!("list {expected} coordinates (one per cable, at most six)"),
                ));
            }
            Ok(out)
        }
    }
}

/// The home pose `[x, y, z, roll, pitch, yaw]`: six finite values, positions within
/// [`MAX_COORDINATE`] and angles within [`MAX_ANGLE`].
pub(super) fn home(home: &SArr, ck: &Checker<'_>) -> Result<Pose, Error> {
    let h: [f64; 6] = ck.exact(home, "home", "[x, y, z, roll, pitch, yaw] in m and rad")?;
    if h.iter().any(|x| !x.is_finite()) {
        return Err(ck.err(
            home.span(),
            "home",
            "the home pose has a non-finite component".into(),
            "give [x, y, z, roll, pitch, yaw] in m and rad",
        ));
    }
    for (k, name) in Coordinate::ALL.iter().map(|c| c.name()).enumerate() {
        let (max, unit) = if k < 3 {
            (MAX_COORDINATE, "m")
        } else {
            (MAX_ANGLE, "rad")
        };
        ck.at_most(home.span(), "home", &format!("{name} = "), h[k], max, unit)?;
    }
    Ok(Pose::new(h[0], h[1], h[2], h[3], h[4], h[5]))
}
