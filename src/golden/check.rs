//! The golden decision, made once: a frame held to its golden under a bless policy gives one
//! typed [`Outcome`], and the files a check leaves for review are named one way
//! ([`Artifacts`]).
//!
//! Both the API ([`crate::harness::Goldens`]) and the suite ([`crate::harness::run_suite`]) call
//! [`check`]; they differ only in which artifacts they write (the suite's report shows every
//! case, the API writes only for a case that needs a person's eyes).

use std::path::{Path, PathBuf};

use crate::frame::{Color, Frame, write_png};

use super::compare::{Report, compare};
use super::diff::heatmap;
use super::policy::Bless;
use super::report::Status;
use super::store::{GoldenError, read_golden_for, write_golden};
use super::tolerance::Tolerance;

/// How a golden was wrong: what a bless replaces, or what a check that may not bless reports.
#[derive(Debug)]
#[non_exhaustive]
pub enum Wrong {
    /// The frame did not match it.
    Failed(Report),
    /// There was none.
    Missing,
    /// It could not be used: unreadable, or of another size than the frame.
    Unusable(GoldenError),
}

/// What holding a frame to its golden found, and did.
#[derive(Debug)]
#[non_exhaustive]
pub enum Outcome {
    /// The frame matched its golden (which is never rewritten).
    Passed(Report),
    /// It did not match; the golden was left as it is.
    Failed(Report),
    /// There was no golden, and none was written.
    Missing,
    /// The golden could not be used, and was left as it is.
    Unusable(GoldenError),
    /// The golden was wrong, and the policy let the frame replace it.
    Blessed {
        /// The golden written.
        golden: PathBuf,
        /// How the golden it replaced was wrong.
        was: Wrong,
    },
}

impl Outcome {
    /// The comparison with the golden, where one was made (for a blessed golden: with the one it
    /// replaced).
    pub fn report(&self) -> Option<&Report> {
        match self {
            Outcome::Passed(r) | Outcome::Failed(r) | Outcome::Blessed { was: Wrong::Failed(r), .. } => Some(r),
            _ => None,
        }
    }

    /// The status the suite's report gives it.
    pub fn status(&self) -> Status {
        match self {
            Outcome::Passed(_) => Status::Pass,
            Outcome::Failed(_) => Status::Fail,
            Outcome::Missing => Status::Missing,
            Outcome::Unusable(_) => Status::Error,
            Outcome::Blessed { .. } => Status::Blessed,
        }
    }
}

/// A check's outcome and the golden as read, for the caller's artifacts.
#[derive(Debug)]
pub struct Checked {
    /// What the check found and did.
    pub outcome: Outcome,
    /// The golden as it was before the check, where it could be read.
    pub expected: Option<Frame>,
}

/// Holds `frame` to the golden at `golden` with `tolerance`, and writes the frame as the golden
/// where it is wrong and `policy` allows: the one place pass, fail and bless are decided.
///
/// A golden that matched is never rewritten. The error is a comparison that could not be made,
/// or a golden that could not be written; a golden that cannot be read is an outcome
/// ([`Outcome::Unusable`], or blessed), not an error.
pub fn check(golden: &Path, frame: &Frame, tolerance: &Tolerance, policy: Bless) -> Result<Checked, GoldenError> {
    let (wrong, expected) = match read_golden_for(golden, frame) {
        Ok(expected) => {
            let report = compare(frame, &expected, tolerance)
                .map_err(|source| GoldenError::Compare { path: golden.to_path_buf(), source })?;
            if report.passed() {
                return Ok(Checked { outcome: Outcome::Passed(report), expected: Some(expected) });
            }
            (Wrong::Failed(report), Some(expected))
        }
        Err(GoldenError::Missing(_)) => (Wrong::Missing, None),
        Err(e @ (GoldenError::Unreadable { .. } | GoldenError::Size { .. })) => (Wrong::Unusable(e), None),
        Err(e) => return Err(e),
    };
    let outcome = if policy.writes(matches!(wrong, Wrong::Missing)) {
        write_golden(golden, frame)?;
        Outcome::Blessed { golden: golden.to_path_buf(), was: wrong }
    } else {
        match wrong {
            Wrong::Failed(r) => Outcome::Failed(r),
            Wrong::Missing => Outcome::Missing,
            Wrong::Unusable(e) => Outcome::Unusable(e),
        }
    };
    Ok(Checked { outcome, expected })
}

/// The files left beside a check for review, named one way wherever a check runs:
/// `<out>/<name>/actual.png` (the frame; where the golden is missing, the candidate),
/// `expected.png` (the golden) and `diff.png` (the heatmap, [`heatmap`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Artifacts {
    /// The frame.
    pub actual: PathBuf,
    /// The golden, as read.
    pub expected: PathBuf,
    /// The difference heatmap.
    pub diff: PathBuf,
}

impl Artifacts {
    /// The artifacts of the check `name` under `out`.
    pub fn new(out: &Path, name: &str) -> Self {
        let folder = out.join(name);
        Artifacts {
            actual: folder.join("actual.png"),
            expected: folder.join("expected.png"),
            diff: folder.join("diff.png"),
        }
    }

    /// Writes the frame, and the golden with the heatmap where `expected` is given; the paths
    /// written, in that order.
    pub fn write(&self, frame: &Frame, expected: Option<&Frame>) -> Result<Vec<PathBuf>, GoldenError> {
        write_png(frame, &self.actual, frame.color.format())?;
        let mut written = vec![self.actual.clone()];
        if let Some(expected) = expected {
            write_png(expected, &self.expected, expected.color.format())?;
            let heat = Frame { color: Color::Srgb8(heatmap(frame, expected)), depth: None, ..expected.clone() };
            write_png(&heat, &self.diff, heat.color.format())?;
            written.extend([self.expected.clone(), self.diff.clone()]);
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::ColorFormat;

    fn gray(level: u8) -> Frame {
        Frame { width: 2, height: 2, color: Color::Srgb8([level, level, level, 255].repeat(4)), depth: None }
    }

    fn folder(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("halfway-check-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn each_state_and_policy_gives_its_outcome_and_only_blessing_writes() {
        let dir = folder("states");
        let golden = dir.join("g.png");
        let t = Tolerance::EXACT;
        // Missing: kept missing by Never, written by either blessing policy.
        assert!(matches!(check(&golden, &gray(10), &t, Bless::Never).unwrap().outcome, Outcome::Missing));
        assert!(!golden.exists());
        let c = check(&golden, &gray(10), &t, Bless::WhereMissing).unwrap();
        assert!(matches!(c.outcome, Outcome::Blessed { was: Wrong::Missing, .. }) && c.expected.is_none());
        let stored = std::fs::read(&golden).unwrap();
        // Matching: passed under every policy, never rewritten.
        for policy in [Bless::Never, Bless::WhereMissing, Bless::WhereWrong] {
            let c = check(&golden, &gray(10), &t, policy).unwrap();
            assert!(matches!(c.outcome, Outcome::Passed(_)), "{policy:?}: {:?}", c.outcome);
            assert_eq!(c.expected, Some(gray(10)));
        }
        // Failing: WhereMissing leaves it, WhereWrong replaces it (the comparison kept).
        let c = check(&golden, &gray(20), &t, Bless::WhereMissing).unwrap();
        assert!(matches!(&c.outcome, Outcome::Failed(r) if r.max_error == 10.0), "{:?}", c.outcome);
        assert_eq!(std::fs::read(&golden).unwrap(), stored, "a policy for missing goldens rewrote a failing one");
        let c = check(&golden, &gray(20), &t, Bless::WhereWrong).unwrap();
        assert!(matches!(c.outcome, Outcome::Blessed { was: Wrong::Failed(_), .. }), "{:?}", c.outcome);
        assert_eq!(c.outcome.report().map(|r| r.max_error), Some(10.0));
        assert_eq!(crate::golden::read_golden(&golden, ColorFormat::Srgb8).unwrap(), gray(20));
        // Unusable: an outcome (an error status), replaced only where wrong goldens are.
        std::fs::write(&golden, b"not a png").unwrap();
        let c = check(&golden, &gray(20), &t, Bless::WhereMissing).unwrap();
        assert!(matches!(c.outcome, Outcome::Unusable(GoldenError::Unreadable { .. })), "{:?}", c.outcome);
        assert_eq!(c.outcome.status(), Status::Error);
        let c = check(&golden, &gray(20), &t, Bless::WhereWrong).unwrap();
        assert!(matches!(c.outcome, Outcome::Blessed { was: Wrong::Unusable(_), .. }));
        assert_eq!(c.outcome.status(), Status::Blessed);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn artifacts_are_named_one_way_and_the_heatmap_only_beside_a_golden() {
        let dir = folder("artifacts");
        let a = Artifacts::new(&dir, "case");
        assert_eq!(a.diff, dir.join("case").join("diff.png"));
        assert_eq!(a.write(&gray(1), None).unwrap(), vec![dir.join("case/actual.png")]);
        assert!(!a.expected.exists() && !a.diff.exists());
        assert_eq!(a.write(&gray(1), Some(&gray(2))).unwrap().len(), 3);
        assert!(a.expected.exists() && a.diff.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
