//! `mctspo plot`: the curves behind Figure 2 against hand computation, and the SVG the
//! binary writes (a well-formed XML document with a panel per env, axes, legend and the
//! family colours).

use crate::support::report_common;

use mctspo::report::plot::Figure;
use mctspo::report::records;
use report_common::{Run, assert_bad_input, mctspo, s, stderr, stdout, write_all};

const B: u64 = 5000;
const K3: &str = "k0.3_a0.3_c1.414";
const K5: &str = "k0.5_a0.5_c1.414";

fn curve_run(trial: u32, curve: Vec<(u64, Option<f64>)>) -> Run<'static> {
    Run { env: "acrobot", algo: "mctspo", config: K3, trial, complete: true, budget: B, curve }
}

fn runs() -> Vec<Run<'static>> {
    vec![
        // The best MCTSPO config on acrobot (final mean 0.5 against 0.2), with curves whose
        // grid values are worked out in `curves_follow_the_step_function_on_the_grid`.
        curve_run(0, vec![(0, None), (100, Some(0.1)), (2600, Some(0.2))]),
        curve_run(1, vec![(100, Some(0.0)), (2400, Some(0.4)), (5000, Some(0.4))]),
        curve_run(2, vec![(50, Some(0.3)), (4975, Some(0.9))]),
        Run::complete("acrobot", "mctspo", K5, 0, B, 0.1),
        Run::complete("acrobot", "mctspo", K5, 1, B, 0.3),
        Run::complete("acrobot", "deep-ga", "p100", 0, B, 0.25),
        Run::complete("acrobot", "deep-ga", "p100", 1, B, 0.35),
        Run::complete("acrobot", "trpo", "kl0.1", 0, B, 0.0),
        Run::complete("hopper", "mctspo", "k0.3_a0.3_c10", 0, 4 * B, 300.0),
        Run::complete("hopper", "trpo", "kl1", 0, 4 * B, -1.5),
        Run::running("hopper", "mctspo", "k0.3_a0.3_c10", 1, 4 * B, 900.0, 100),
    ]
}

fn se(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let ss: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
    (ss / (v.len() - 1) as f64).sqrt() / (v.len() as f64).sqrt()
}

#[test]
fn curves_follow_the_step_function_on_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let fig = Figure::from_records(&records::scan(dir.path()).unwrap()).unwrap();
    assert_eq!(
        fig.panels.iter().map(|p| p.env.as_str()).collect::<Vec<_>>(),
        ["acrobot", "hopper"]
    );
    let acrobot = &fig.panels[0];
    let drawn: Vec<(&str, &str)> =
        acrobot.series.iter().map(|s| (s.algo.as_str(), s.config.as_str())).collect();
    assert_eq!(drawn, [("mctspo", K3), ("deep-ga", "p100"), ("trpo", "kl0.1")]);
    let m = &acrobot.series[0];
    assert_eq!((m.n, m.budget), (3, B));
    // Grid 25, 50, ..., 5000. Trial 0 has no best before step 100, so the curve starts
    // there: trials at 0.1, 0.0, 0.3.
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    let at = |x: f64| *m.points.iter().find(|p| p.0 == x).unwrap();
    assert_eq!(m.points[0].0, 100.0);
    assert_eq!(m.points.len(), 200 - 3);
    let check = |x: f64, vals: &[f64]| {
        let (_, mean, err) = at(x);
        assert!(close(mean, vals.iter().sum::<f64>() / 3.0), "mean at {x}: {mean}");
        assert!(close(err, se(vals)), "std error at {x}: {err}");
    };
    check(100.0, &[0.1, 0.0, 0.3]);
    check(2375.0, &[0.1, 0.0, 0.3]);
    check(2400.0, &[0.1, 0.4, 0.3]); // right-continuous: the row at 2400 counts at 2400
    check(2600.0, &[0.2, 0.4, 0.3]);
    check(4950.0, &[0.2, 0.4, 0.3]);
    check(4975.0, &[0.2, 0.4, 0.9]);
    check(5000.0, &[0.2, 0.4, 0.9]); // trial 0's last value carried forward
    // A single trial: zero band, its own budget as the grid's end.
    let hopper_trpo = &fig.panels[1].series[1];
    assert_eq!((hopper_trpo.n, hopper_trpo.budget), (1, 4 * B));
    assert_eq!(*hopper_trpo.points.last().unwrap(), (20000.0, -1.5, 0.0));
    assert_eq!(fig.incomplete, ["hopper mctspo-k0.3_a0.3_c10 trial-1"]);
}

#[test]
fn binary_writes_a_parseable_svg_with_panels_axes_legend_and_colours() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let out = dir.path().join("figure2.svg");
    let o = mctspo(&["plot", s(dir.path()), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("acrobot: mctspo k0.3_a0.3_c1.414 (n=3)"), "{}", stdout(&o));
    assert!(stderr(&o).contains("hopper mctspo-k0.3_a0.3_c10 trial-1"), "{}", stderr(&o));
    assert!(!dir.path().join("figure2.svg.tmp").exists());

    let text = std::fs::read_to_string(&out).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    // Two panels side by side.
    let width: f64 = root.attribute("width").unwrap().parse().unwrap();
    let height: f64 = root.attribute("height").unwrap().parse().unwrap();
    assert!(width > 1.5 * height, "{width} x {height}");

    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    let count = |t: &str| texts.iter().filter(|x| *x == t).count();
    assert_eq!(count("acrobot"), 1);
    assert_eq!(count("hopper"), 1);
    assert_eq!(count("env steps, charged nominal"), 2);
    assert_eq!(count("best return"), 2);
    // The legend counts the trials that reached the goal (these records predate the goal
    // keys: a final best >= half the bonus, 0.9 of 0.2, 0.4, 0.9 here).
    assert_eq!(count("MCTSPO k0.3_a0.3_c1.414 (goal in 1 of 3)"), 1);
    assert_eq!(count("Deep GA p100 (goal in 0 of 2)"), 1);
    assert_eq!(count("TRPO kl0.1 (goal in 0 of 1)"), 1);
    assert_eq!(count("TRPO kl1 (goal in 0 of 1)"), 1);
    assert!(!texts.iter().any(|t| t.contains(K5)), "only the best config is drawn");

    // Mean curves are polylines in the family colour; bands are translucent polygons.
    let strokes = |colour: &str| {
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(colour))
            .count()
    };
    // Each drawn series: its curve plus its legend swatch.
    assert_eq!(strokes("#FF0000"), 4, "MCTSPO red, two panels");
    assert_eq!(strokes("#008000"), 2, "Deep GA green, acrobot only");
    assert_eq!(strokes("#0000FF"), 4, "TRPO blue, two panels");
    let bands = doc
        .descendants()
        .filter(|n| n.has_tag_name("polygon") && n.attribute("fill") == Some("#FF0000"))
        .count();
    assert_eq!(bands, 2);
}

#[test]
fn nothing_complete_or_an_unwritable_output_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &[Run::running("acrobot", "trpo", "kl0.1", 0, B, 0.0, 100)]);
    let line = assert_bad_input(&mctspo(&["plot", s(dir.path()), "--out", "x.svg"]));
    assert!(line.contains("no complete runs"), "{line}");

    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let out = dir.path().join("missing-dir/figure.svg");
    let line = assert_bad_input(&mctspo(&["plot", s(dir.path()), "--out", s(&out)]));
    assert!(line.contains("figure.svg"), "{line}");
    // A curve that contradicts its record is named.
    std::fs::write(
        dir.path().join("acrobot/trpo-kl0.1/trial-0.csv"),
        "env,algo,config,trial,env_steps,episodes,best_return,wall_s\nacrobot,trpo,kl0.1,0,5000,50,0.7,1\n",
    )
    .unwrap();
    let line = assert_bad_input(&mctspo(&["plot", s(dir.path()), "--out", "x.svg"]));
    assert!(line.contains("trpo-kl0.1/trial-0.csv") && line.contains("disagrees"), "{line}");
}

#[test]
fn plot_options_choose_envs_configs_band_and_trial_lines() {
    use mctspo::report::plot::{Band, PlotOptions};
    let dir = tempfile::tempdir().unwrap();
    write_all(dir.path(), &runs());
    let recs = records::scan(dir.path()).unwrap();
    let options = PlotOptions {
        envs: Some(vec!["hopper".into(), "acrobot".into()]),
        configs: Some(vec![K5.into(), "mctspo-k0.3_a0.3_c10".into(), "p100".into()]),
        band: Band::Bootstrap,
        trials: true,
        logx: true,
        min_trials: 0,
    };
    let fig = Figure::with_options(&recs, &options).unwrap();
    let envs: Vec<&str> = fig.panels.iter().map(|p| p.env.as_str()).collect();
    assert_eq!(envs, ["hopper", "acrobot"], "the order asked for");
    let drawn: Vec<&str> = fig.panels[1].series.iter().map(|s| s.config.as_str()).collect();
    assert_eq!(drawn, [K5, "p100"], "the configs asked for, not the best ones");
    let k5 = &fig.panels[1].series[0];
    assert_eq!(k5.trial_lines.len(), 2, "a line per trial");
    assert_eq!(k5.band.len(), k5.points.len());
    // A bootstrap interval of the mean holds the mean and lies within the trials' range
    // (their curves run from 0.1 - 1 and 0.3 - 1 up to 0.1 and 0.3).
    for (&(_, m, _), &(lo, hi)) in k5.points.iter().zip(&k5.band) {
        assert!(-0.9 - 1e-12 <= lo && lo <= m && m <= hi && hi <= 0.3 + 1e-12, "{lo} {m} {hi}");
    }
    assert_eq!(fig.panels[0].count, "nominal", "the axis says how steps were charged");
    let none = PlotOptions { band: Band::None, ..PlotOptions::default() };
    assert!(Figure::with_options(&recs, &none).unwrap().panels[0].series[0].band.is_empty());
    // The binary: the SVG names the log axis; an unknown env or config is one error line.
    let out = dir.path().join("f.svg");
    let o =
        mctspo(&["plot", s(dir.path()), "--out", s(&out), "--logx", "--band", "ci", "--trials"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out).unwrap().contains("(log scale)"));
    for (flag, value) in [("--envs", "ant"), ("--configs", "p7")] {
        let o = mctspo(&["plot", s(dir.path()), "--out", s(&out), flag, value]);
        assert!(assert_bad_input(&o).contains(&format!("{flag} {value}")));
    }
}

#[test]
fn a_best_line_chosen_on_fewer_trials_says_so_and_min_trials_sets_a_floor() {
    use mctspo::report::plot::PlotOptions;
    let dir = tempfile::tempdir().unwrap();
    // K3's one trial (0.9) tops K5's three (mean 0.2): a choice between unequal cells.
    let mut v = vec![Run::complete("acrobot", "mctspo", K3, 0, B, 0.9)];
    v.extend((0..3).map(|k| Run::complete("acrobot", "mctspo", K5, k, B, 0.1 * (k + 1) as f64)));
    write_all(dir.path(), &v);
    let recs = records::scan(dir.path()).unwrap();
    let fig = Figure::from_records(&recs).unwrap();
    let line = &fig.panels[0].series[0];
    assert_eq!((line.config.as_str(), line.n, line.fewer_trials_than), (K3, 1, Some(3)));
    assert!(
        fig.describe().contains("(n=1, fewer trials than its family's 3)"),
        "{}",
        fig.describe()
    );
    let floor = PlotOptions { min_trials: 3, ..PlotOptions::default() };
    let fig = Figure::with_options(&recs, &floor).unwrap();
    let line = &fig.panels[0].series[0];
    assert_eq!((line.config.as_str(), line.n, line.fewer_trials_than), (K5, 3, None));
    // The binary: the floor; and a floor beside --configs (which chooses no best) refused.
    let out = dir.path().join("f.svg");
    let o = mctspo(&["plot", s(dir.path()), "--out", s(&out), "--min-trials", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains(&format!("mctspo {K5} (n=3)")), "{}", stdout(&o));
    let o =
        mctspo(&["plot", s(dir.path()), "--out", s(&out), "--min-trials", "3", "--configs", K5]);
    assert!(assert_bad_input(&o).contains("--min-trials"));
    assert_bad_input(&mctspo(&["plot", s(dir.path()), "--out", s(&out), "--min-trials", "0"]));
}
