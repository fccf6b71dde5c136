//! The safe MuJoCo layer: loading, stepping, errors, warnings, threads.

use std::sync::Arc;

use mctspo::envs::mujoco::{Data, MjError, Model, ObjType, Warning, model};

fn box_scene(half: f64) -> String {
    format!(
        "<mujoco><option timestep='0.002'/><worldbody>
           <geom name='floor' type='plane' size='5 5 0.1'/>
           <body name='box' pos='0 0 1'><freejoint/><geom type='box' size='{half} {half} {half}'/></body>
         </worldbody></mujoco>"
    )
}

#[test]
fn library_version_matches_headers() {
    model::init().expect("libmujoco must be the headers' version (2.2.2)");
    assert_eq!(mujoco_sys::mjVERSION_HEADER, 222);
}

#[test]
fn dropped_box_rests_at_its_half_height() {
    for half in [0.1, 0.25] {
        let m = Arc::new(Model::from_xml_str("box.xml", &box_scene(half)).unwrap());
        assert!(m.load_warning().is_none());
        let mut d = Data::new(m.clone()).unwrap();
        let report = d.step(1500).unwrap(); // 3 s: falls 1 m, bounces, settles
        assert!(report.is_clean());
        let z = d.qpos()[2];
        // Rest height = half the box's height, up to MuJoCo's soft-contact penetration.
        assert!((z - half).abs() < 1e-3, "box of half-size {half} rests at z = {z}");
        assert!(d.qvel().iter().all(|v| v.abs() < 1e-3), "box still moving: {:?}", d.qvel());
        // It fell straight: still level, still above the origin.
        assert!(d.qpos()[0].abs() < 1e-6 && d.qpos()[1].abs() < 1e-6);
        assert!((d.qpos()[3] - 1.0).abs() < 1e-6);
    }
}

#[test]
fn missing_file_returns_mujocos_message() {
    let err = Model::from_file(std::path::Path::new("/nonexistent/dir/robot.xml")).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MjError::Load { .. }));
    assert!(text.contains("XML_ERROR_FILE_NOT_FOUND"), "{text}");
    assert!(text.contains("/nonexistent/dir/robot.xml"), "{text}");
    assert!(!text.contains('\n'), "errors are one line: {text}");
}

#[test]
fn malformed_xml_returns_mujocos_message() {
    // Unclosed element: tinyxml2's parse error, as MuJoCo reports it.
    let err =
        Model::from_xml_str("bad.xml", "<mujoco><worldbody><geom size='1'></worldbody></mujoco>")
            .unwrap_err()
            .to_string();
    assert!(err.contains("XML_ERROR_MISMATCHED_ELEMENT"), "{err}");
    // Well-formed XML that MuJoCo's schema rejects.
    let err = Model::from_xml_str(
        "bad.xml",
        "<mujoco><worldbody><geom type='cube' size='1'/></worldbody></mujoco>",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("invalid keyword: 'cube'"), "{err}");
    // The same from a file on disk.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.xml");
    std::fs::write(&path, "<mujoco><worldbody>").unwrap();
    let err = Model::from_file(&path).unwrap_err().to_string();
    assert!(err.contains("XML parse error"), "{err}");
    // The process goes on: a good model still loads and steps.
    let m = Arc::new(Model::from_xml_str("box.xml", &box_scene(0.1)).unwrap());
    Data::new(m).unwrap().step(10).unwrap();
}

#[test]
fn nan_in_qvel_is_reported_as_a_reset() {
    let m = Arc::new(Model::from_xml_str("box.xml", &box_scene(0.1)).unwrap());
    let mut d = Data::new(m.clone()).unwrap();
    assert!(d.step(50).unwrap().is_clean());
    let t_before = d.time();
    d.qvel_mut()[2] = f64::NAN;
    let report = d.step(1).unwrap();
    assert!(report.nan_reset(), "{report:?}");
    let fired: Vec<Warning> = report.fired().map(|(w, _, _)| w).collect();
    assert_eq!(fired, vec![Warning::BadQvel]);
    // MuJoCo reset the state silently and took the step from there: time restarted at
    // one timestep, qpos one step of free fall away from qpos0.
    assert!(t_before > 0.09);
    assert_eq!(d.time(), m.timestep());
    for (q, q0) in d.qpos().iter().zip(m.qpos0()) {
        assert!((q - q0).abs() < 1e-3, "{:?} vs {:?}", d.qpos(), m.qpos0());
    }
    assert!(d.qvel().iter().all(|v| v.is_finite()));
    // MuJoCo's own text reached Rust (not a file, not stdout).
    let text = report.describe();
    assert!(text.to_lowercase().contains("qvel"), "{text}");
    assert_eq!(d.warning_totals()[Warning::BadQvel as usize], 1);
    // Stepping on is clean again.
    assert!(d.step(5).unwrap().is_clean());
}

#[test]
fn full_contact_buffer_is_reported() {
    // Two boxes on the floor, room for one contact.
    let xml = "<mujoco><size nconmax='1' njmax='20'/><worldbody>
        <geom name='floor' type='plane' size='5 5 0.1'/>
        <body pos='0 0 0.1'><freejoint/><geom type='box' size='.1 .1 .1'/></body>
        <body pos='1 0 0.1'><freejoint/><geom type='box' size='.1 .1 .1'/></body>
      </worldbody></mujoco>";
    let m = Arc::new(Model::from_xml_str("full.xml", xml).unwrap());
    let mut d = Data::new(m).unwrap();
    let report = d.step(5).unwrap();
    assert!(report.fired().any(|(w, n, _)| w == Warning::ContactFull && n > 0), "{report:?}");
    assert!(!report.nan_reset());
    assert!(model::last_warning().is_some());
}

#[test]
fn split_step_is_the_same_physics_as_mj_step() {
    let m = mctspo::envs::mujoco::robots::HOPPER.embedded_model().unwrap();
    let mut a = Data::new(m.clone()).unwrap();
    let mut b = Data::new(m.clone()).unwrap();
    for t in 0..300 {
        let u = [(t as f64 * 0.1).sin(), (t as f64 * 0.17).cos(), -0.5];
        a.ctrl_mut().copy_from_slice(&u);
        b.ctrl_mut().copy_from_slice(&u);
        a.step(4).unwrap();
        b.step_split(4).unwrap();
        assert_eq!(a.qpos(), b.qpos(), "step {t}");
        assert_eq!(a.qvel(), b.qvel(), "step {t}");
    }
    // After the split step the kinematics describe the current qpos: recomputing them
    // changes nothing.
    let xipos = b.xipos().to_vec();
    b.forward().unwrap();
    assert_eq!(xipos, b.xipos());
}

#[test]
fn model_is_shared_by_threads_each_with_its_own_data() {
    let m = Arc::new(Model::from_xml_str("box.xml", &box_scene(0.1)).unwrap());
    let run = |m: Arc<Model>| {
        let mut d = Data::new(m).unwrap();
        d.qvel_mut()[0] = 0.3;
        d.step(400).unwrap();
        d.qpos().to_vec()
    };
    let alone = run(m.clone());
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let m = m.clone();
            std::thread::spawn(move || run(m))
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), alone);
    }
}

#[test]
fn model_is_send_sync_and_data_is_send() {
    fn send_sync<T: Send + Sync>() {}
    fn send<T: Send>() {}
    send_sync::<Model>();
    send_sync::<Arc<Model>>();
    send::<Data>();
}

#[test]
fn names_and_ids() {
    let m = Model::from_xml_str("box.xml", &box_scene(0.1)).unwrap();
    assert_eq!(m.name2id(ObjType::Geom, "floor"), Some(0));
    assert_eq!(m.name2id(ObjType::Body, "box"), Some(1));
    assert_eq!(m.name2id(ObjType::Body, "nothing"), None);
    assert_eq!(m.id2name(ObjType::Body, 1), Some("box"));
    assert_eq!(m.id2name(ObjType::Body, 99), None);
}
