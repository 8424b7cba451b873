//! `lafm quickstart` as a library call, at toy step counts: every stage runs, the report is
//! written and says what it measured, an interrupted run resumes to the same report.

use std::sync::atomic::AtomicBool;

use lafm::policy::Method;
use lafm::quickstart::{Options, run};

#[test]
fn quickstart_runs_every_stage_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let opts = Options { out: tmp.path().join("qs"), steps: 20, lam_steps: 20, show_progress: false };
    // Interrupted at once: the LAM stops after its first step with a checkpoint, no report yet.
    assert!(run(&opts, &AtomicBool::new(true)).unwrap().is_none());
    assert!(opts.out.join("lam/checkpoint").is_dir() && !opts.out.join("report.md").exists());
    let report = run(&opts, &AtomicBool::new(false)).unwrap().expect("finished");
    assert_eq!(report.rows.iter().map(|r| r.0).collect::<Vec<_>>(), [Method::Lafm, Method::Fm]);
    assert!(report.codes_used >= 1 && report.codes_used <= report.num_codes);
    assert!((0.0..=1.0).contains(&report.nmi));
    let (lafm, fm) = (&report.rows[0].1, &report.rows[1].1);
    assert!(lafm.ce_accuracy.is_some() && fm.ce_accuracy.is_none());
    let md = std::fs::read_to_string(opts.out.join("report.md")).unwrap();
    assert_eq!(md, report.to_string());
    assert!(md.contains(&format!("| lafm | {:.4} |", lafm.action_l1)) && md.contains(&format!("| fm | {:.4} |", fm.action_l1)), "{md}");
    for png in ["flow", "curves", "priors"] {
        assert!(opts.out.join(format!("plots/{png}.png")).is_file(), "{png}.png missing");
    }
    // Everything is there: a second run only re-evaluates, with the same numbers.
    let again = run(&opts, &AtomicBool::new(false)).unwrap().expect("finished");
    assert_eq!(again.to_string(), md);
}
