//! Determinism where the threads really split the work: the same seed gives the same bytes
//! in every written file (apart from the wall time and the thread count) with one and with
//! two threads, on a specimen large enough that both parallel passes of the step run as
//! several rayon tasks.

use std::path::{Path, PathBuf};

use cemdem::lab::JumpLimit;
use cemdem::lab::{run_cyclic_scene, run_monotonic_scene};
use cemdem::output::{write_cyclic_outputs, write_monotonic_outputs};
use cemdem::scene::Scene;
use cemdem::solver::ParallelTasks;

/// Tasks each pass must offer for two threads to share it in earnest.
const MIN_TASKS: usize = 4;

/// The tests of this file run one at a time: two pools of two threads on a two-core machine
/// leave a worker too little CPU to take its share, and the share is what is checked.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cemdem-threads-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `summary.json` without the lines that may differ between thread counts.
fn summary_without_wall_time(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("summary.json"))
        .unwrap()
        .lines()
        .filter(|l| !l.contains("\"wall_s\"") && !l.contains("\"threads\""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Least share of the pair work each of two threads must have done for the run to count as
/// split between them.
const MIN_SHARE: f64 = 0.1;

fn assert_split(tasks: ParallelTasks, threads: usize) {
    assert!(
        tasks.pair_tasks >= MIN_TASKS && tasks.integration_tasks >= MIN_TASKS,
        "the specimen no longer splits the step into {MIN_TASKS} tasks per pass: {tasks:?}"
    );
    // The work the threads did, not the tasks offered: with two threads, both computed a
    // real share of the pairs; with one, one worker did all of it.
    let work = tasks.pair_work_by_worker;
    let total: u64 = work.iter().sum();
    let busy = work
        .iter()
        .filter(|&&w| w as f64 >= MIN_SHARE * total as f64)
        .count();
    assert!(total > 0, "no pair work recorded: {work:?}");
    println!(
        "{threads} thread(s): pair work by worker {:?}",
        &work[..threads.max(2)]
    );
    // A worker that gets too little CPU to steal (another process loading the second core)
    // fails this too: the check needs the machine to itself, as CI gives it.
    assert_eq!(
        busy, threads,
        "pair work by worker thread: {work:?} (is another process loading the cores?)"
    );
}

fn assert_same_files(a: &Path, b: &Path, files: &[&str]) {
    assert_eq!(summary_without_wall_time(a), summary_without_wall_time(b));
    for f in files {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty(), "{f} is empty");
        assert!(x == y, "{f} differs between one and two threads");
    }
}

#[test]
fn a_monotonic_run_writes_the_same_bytes_with_one_and_two_threads() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let scene = Scene::load(Path::new("tests/data/threads_monotonic.toml")).unwrap();
    let dirs = [out_dir("mono-1"), out_dir("mono-2")];
    for (threads, dir) in [1, 2].into_iter().zip(&dirs) {
        let run = pool(threads)
            .install(|| run_monotonic_scene(&scene, &mut |_| {}))
            .unwrap();
        assert_split(run.parallel_tasks, threads);
        assert!(run.result.curve.len() > 50);
        write_monotonic_outputs(&run, &scene, dir).unwrap();
    }
    assert_same_files(&dirs[0], &dirs[1], &["curve.csv"]);
    for d in &dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_cyclic_run_writes_the_same_bytes_with_one_and_two_threads() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let scene = Scene::load(Path::new("tests/data/threads_cyclic.toml")).unwrap();
    let dirs = [out_dir("cyc-1"), out_dir("cyc-2")];
    let mut tired = false;
    for (threads, dir) in [1, 2].into_iter().zip(&dirs) {
        let run = pool(threads)
            .install(|| run_cyclic_scene(&scene, &mut |_| {}))
            .unwrap();
        assert_split(run.parallel_tasks, threads);
        assert_eq!(run.result.cycles.len(), 2);
        // The first cycle's jump was set by a tiring bond, not `none`.
        tired = run.result.cycles[0].limit != JumpLimit::None;
        write_cyclic_outputs(&run, &scene, dir).unwrap();
    }
    // Bonds tired, so the parallel end-of-cycle pass changed them before the second cycle.
    assert!(tired, "no bond tired: the fatigue pass was not exercised");
    assert_same_files(&dirs[0], &dirs[1], &["degradation.csv"]);
    for d in &dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}
