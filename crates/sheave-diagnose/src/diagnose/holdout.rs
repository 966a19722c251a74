//! The held-out split of a log (`docs/diagnosis.md`, "Held-out data").

use sheave_estimate::Dataset;

/// Splits rows for held-out validation: every third segment when there are at least
/// three, else every third of ten time blocks (`docs/diagnosis.md`, "Held-out data").
pub(super) fn split(data: &Dataset, rows: &[usize]) -> (Vec<usize>, Vec<usize>, String) {
    let segs = data.segments();
    let mut seg_of = vec![0usize; data.len()];
    for (k, s) in segs.iter().enumerate() {
        for r in s.clone() {
            seg_of[r] = k;
        }
    }
    if segs.len() >= 3 {
        let (h, t): (Vec<usize>, Vec<usize>) = rows.iter().partition(|&&r| seg_of[r] % 3 == 2);
        return (
            t,
            h,
            format!(
                "every third segment of the log ({} of {})",
                segs.len() / 3,
                segs.len()
            ),
        );
    }
    let n = rows.len();
    let mut t = Vec::new();
    let mut h = Vec::new();
    for (i, &r) in rows.iter().enumerate() {
        if (i * 10 / n.max(1)) % 3 == 2 {
            h.push(r);
        } else {
            t.push(r);
        }
    }
    (
        t,
        h,
        "every third of ten time blocks (the log has fewer than three segments)".into(),
    )
}
