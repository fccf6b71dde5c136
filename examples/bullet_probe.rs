//! The project's side of the comparison with pybullet's robots (issue 23; docs/robots.md,
//! "Against Bullet"). The tests compare the same numbers against `tests/data/bullet/`
//! themselves; this example writes them out and prints the comparison for the docs.
//!
//! Usage:
//! - `bullet_probe reset-angles FILE`: the fixed reset draw of hopper, half-cheetah and
//!   ant (robot,joint,angle), which `tools/bullet-reference/` reads;
//! - `bullet_probe measure DIR`: the project's links.csv, response.csv, drops.csv,
//!   drops-summary.csv and episodes.csv, in the formats of `tests/data/bullet/`;
//! - `bullet_probe compare BULLET_DIR PROJECT_DIR`: Markdown tables of the two side by side.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use mctspo::envs::mujoco::Robot;
use mctspo::envs::mujoco::probe::{self, DropStart};
use mctspo::envs::mujoco::robots::{ANT, HALF_CHEETAH, HOPPER};

static ROBOTS: [&Robot; 3] = [&HOPPER, &HALF_CHEETAH, &ANT];
const EPISODES: u64 = 100;

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2)
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
}

fn reset_angles(path: &Path) {
    let mut s = String::from("robot,joint,angle\n");
    for r in &ROBOTS {
        for (joint, a) in probe::reset_angles(r).unwrap_or_else(|e| fail(e)) {
            writeln!(s, "{},{joint},{a:?}", r.name).unwrap();
        }
    }
    write(path, &s);
}

fn measure(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap_or_else(|e| fail(format!("{}: {e}", dir.display())));
    let mut links = String::from("robot,link,mass,com_x,com_y,com_z,ixx,iyy,izz,ixy,ixz,iyz\n");
    let mut response = String::from("robot,joint,qvel\n");
    let mut drops = String::from("robot,start,step,z,pitch\n");
    let mut summary = String::from("robot,start,first_not_alive\n");
    let mut episodes = String::from("robot,episode,length,fell,goal\n");
    for r in &ROBOTS {
        for l in probe::link_inertias(r).unwrap_or_else(|e| fail(e)) {
            let [x, y, z] = l.com;
            let [a, b, c, d, e, f] = l.inertia;
            writeln!(
                links,
                "{},{},{:?},{x:?},{y:?},{z:?},{a:?},{b:?},{c:?},{d:?},{e:?},{f:?}",
                r.name, l.body, l.mass
            )
            .unwrap();
        }
        for (joint, v) in probe::joint_response(r).unwrap_or_else(|e| fail(e)) {
            writeln!(response, "{},{joint},{v:?}", r.name).unwrap();
        }
        for start in [DropStart::Reset, DropStart::Zero] {
            let d = probe::zero_action_drop(r, start).unwrap_or_else(|e| fail(e));
            for (t, (z, p)) in d.z.iter().zip(&d.pitch).enumerate() {
                writeln!(drops, "{},{},{},{z:?},{p:?}", r.name, start.name(), t + 1).unwrap();
            }
            let first = d.first_not_alive.map_or(String::new(), |t| t.to_string());
            writeln!(summary, "{},{},{first}", r.name, start.name()).unwrap();
        }
        for (k, e) in
            probe::random_episodes(r, EPISODES).unwrap_or_else(|e| fail(e)).iter().enumerate()
        {
            writeln!(episodes, "{},{k},{},{},{}", r.name, e.length, e.fell as u8, e.goal as u8)
                .unwrap();
        }
    }
    write(&dir.join("links.csv"), &links);
    write(&dir.join("response.csv"), &response);
    write(&dir.join("drops.csv"), &drops);
    write(&dir.join("drops-summary.csv"), &summary);
    write(&dir.join("episodes.csv"), &episodes);
}

/// Rows of a CSV file as header-keyed maps.
fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
    lines
        .filter(|l| !l.is_empty())
        .map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect())
        .collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key].parse().unwrap_or_else(|_| fail(format!("`{key}` is not a number in {row:?}")))
}

fn compare(bullet: &Path, project: &Path) {
    let pick = |rows: &[BTreeMap<String, String>], robot: &str, key: &str, val: &str| {
        rows.iter().find(|r| r["robot"] == robot && r[key] == val).cloned()
    };
    println!("| robot | link | mass B / P (kg) | com B | com P | I diag B | I diag P |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    let (lb, lp) = (read_csv(&bullet.join("links.csv")), read_csv(&project.join("links.csv")));
    for b in &lb {
        let Some(p) = pick(&lp, &b["robot"], "link", &b["link"]) else { continue };
        let v = |r: &BTreeMap<String, String>, ks: &[&str]| {
            ks.iter().map(|k| format!("{:.3}", num(r, k))).collect::<Vec<_>>().join(" ")
        };
        println!(
            "| {} | {} | {:.2} / {:.2} | {} | {} | {} | {} |",
            b["robot"],
            b["link"],
            num(b, "mass"),
            num(&p, "mass"),
            v(b, &["com_x", "com_y", "com_z"]),
            v(&p, &["com_x", "com_y", "com_z"]),
            v(b, &["ixx", "iyy", "izz"]),
            v(&p, &["ixx", "iyy", "izz"]),
        );
    }
    println!("\n| robot | joint | Bullet (rad/s) | project (rad/s) | project / Bullet |");
    println!("| --- | --- | --- | --- | --- |");
    let (rb, rp) =
        (read_csv(&bullet.join("response.csv")), read_csv(&project.join("response.csv")));
    for b in &rb {
        let Some(p) = pick(&rp, &b["robot"], "joint", &b["joint"]) else { continue };
        let (vb, vp) = (num(b, "qvel"), num(&p, "qvel"));
        println!("| {} | {} | {vb:.3} | {vp:.3} | {:.3} |", b["robot"], b["joint"], vp / vb);
    }
    println!("\n| robot | start | first not-alive step, Bullet | project |");
    println!("| --- | --- | --- | --- |");
    let (sb, sp) =
        (read_csv(&bullet.join("drops-summary.csv")), read_csv(&project.join("drops-summary.csv")));
    let never = |s: &str| if s.is_empty() { "never".to_string() } else { s.to_string() };
    for b in &sb {
        let Some(p) = pick(&sp, &b["robot"], "start", &b["start"]) else { continue };
        println!(
            "| {} | {} | {} | {} |",
            b["robot"],
            b["start"],
            never(&b["first_not_alive"]),
            never(&p["first_not_alive"])
        );
    }
    println!("\n| robot | mean length, Bullet | project | falls B / P | goals B / P |");
    println!("| --- | --- | --- | --- | --- |");
    let (eb, ep) =
        (read_csv(&bullet.join("episodes.csv")), read_csv(&project.join("episodes.csv")));
    for r in &ROBOTS {
        let stats = |rows: &[BTreeMap<String, String>]| {
            let mine: Vec<_> = rows.iter().filter(|x| x["robot"] == r.name).collect();
            let n = mine.len().max(1) as f64;
            let mean = mine.iter().map(|x| num(x, "length")).sum::<f64>() / n;
            let falls = mine.iter().filter(|x| x["fell"] == "1").count();
            let goals = mine.iter().filter(|x| x["goal"] == "1").count();
            (mean, falls, goals)
        };
        let ((mb, fb, gb), (mp, fp, gp)) = (stats(&eb), stats(&ep));
        println!("| {} | {mb:.1} | {mp:.1} | {fb} / {fp} | {gb} / {gp} |", r.name);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["reset-angles", file] => reset_angles(Path::new(file)),
        ["measure", dir] => measure(Path::new(dir)),
        ["compare", b, p] => compare(Path::new(b), Path::new(p)),
        _ => fail(
            "usage: bullet_probe reset-angles FILE | measure DIR | compare BULLET_DIR PROJECT_DIR",
        ),
    }
}
