//! A MuJoCo fatal error while stepping (a tiny `<size nstack>`: "Stack overflow" once
//! contacts need solver memory) comes back as an error through the C guard. MuJoCo's own
//! handler would print "Press Enter to exit", wait on stdin, exit(1) and write
//! MUJOCO_LOG.TXT into the working directory. The scenario runs in a child process (this
//! test binary, re-run on one test) in an empty directory with stdin closed, so the
//! parent can check its exit status, its output and that directory.

use std::process::{Command, Stdio};
use std::sync::Arc;

use mctspo::envs::mujoco::{Data, MjError, Model};

const CHILD_ENV: &str = "MCTSPO_FATAL_CHILD";

fn scene(nstack: usize) -> String {
    format!(
        "<mujoco><size nstack='{nstack}'/><worldbody>
           <geom name='floor' type='plane' size='5 5 0.1'/>
           <body pos='0 0 0.5'><freejoint/><geom type='box' size='.1 .1 .1'/></body>
           <body pos='0.5 0 0.5'><freejoint/><geom type='box' size='.1 .1 .1'/></body>
         </worldbody></mujoco>"
    )
}

/// The child's scenario; a no-op unless run by the parent test.
#[test]
fn child_scenario() {
    if std::env::var_os(CHILD_ENV).is_none() {
        return;
    }
    let tiny = Arc::new(Model::from_xml_str("tiny.xml", &scene(200)).unwrap());
    let mut d = Data::new(tiny).unwrap();
    let mut caught = None;
    for _ in 0..1000 {
        match d.step(1) {
            Ok(_) => {}
            Err(e) => {
                caught = Some(e);
                break;
            }
        }
    }
    let e = caught.expect("the tiny stack must overflow once the boxes touch the floor");
    assert!(matches!(e, MjError::Fatal { .. }), "{e:?}");
    println!("caught: {e}");
    // The Data was reset and can be used again; so can the rest of MuJoCo.
    assert_eq!(d.time(), 0.0);
    let ok = Arc::new(Model::from_xml_str("ok.xml", &scene(100_000)).unwrap());
    let mut d2 = Data::new(ok).unwrap();
    d2.step(500).unwrap();
    println!("went on: t = {}", d2.time());
}

#[test]
fn fatal_error_while_stepping_returns_an_error_and_the_process_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "mujoco_fatal::child_scenario", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, "1")
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed: {}\n{stdout}\n{stderr}", out.status);
    assert!(stdout.contains("caught: MuJoCo fatal error in mj_step: Stack overflow"), "{stdout}");
    assert!(stdout.contains("went on: t = 1"), "{stdout}");
    for text in [&stdout, &stderr] {
        assert!(!text.contains("Press Enter"), "{text}");
    }
    let files: Vec<_> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(files.is_empty(), "the child wrote {files:?} (MUJOCO_LOG.TXT?)");
}
