//! `ajfmu-run`: the native co-simulation runner (issue 10).
//!
//!     ajfmu-run SPEC.json [--runs IDS] [--out FILE.csv] [--series DIR]
//!               [--list | --header | --check]
//!
//! Loads the two packaged FMUs named by the spec through the `fmi` crate (each unzipped
//! once per process), checks every key of the spec against their modelDescription.xml
//! (refused before any run, naming the key), then runs the runs in id order, one fresh
//! pair of instances per run, and writes one CSV row per run (header first) to FILE.csv
//! or stdout, each row flushed when its run ends. A run that an FMU refuses records
//! `diverged_at` and the next run goes on.
//!
//! - `--runs 0,4,7-9`: only these run ids (what `scripts/sweep` sends as a batch);
//! - `--series DIR`: also DIR/run-<id>.csv, the 1 ms samples (t, θ, x, e, u, ϕ̂k, det Ĵ);
//! - `--list`: the run table (`run` and the key columns) without running;
//! - `--header`: the CSV header of the output (what `scripts/sweep` expects);
//! - `--check`: validate the spec and exit;
//! - `--bench ROUNDS`: the master's overhead per step on run 0 (runner/src/bench.rs).
//!
//! Spec and metrics: runner/src/spec.rs and runner/src/sim.rs; README, "Sweeps".

mod bench;
mod fmu;
mod json;
mod sim;
mod spec;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use fmu::LoadedFmu;
use spec::Spec;

const USAGE: &str =
    "usage: ajfmu-run SPEC.json [--runs IDS] [--out FILE.csv] [--series DIR] [--list | --header | --check]";

struct Args {
    spec: PathBuf,
    runs: Option<String>,
    out: Option<PathBuf>,
    series: Option<PathBuf>,
    list: bool,
    header: bool,
    check: bool,
    bench: Option<usize>,
}

fn parse_args() -> Result<Args, String> {
    let mut spec = None;
    let mut a = Args {
        spec: PathBuf::new(),
        runs: None,
        out: None,
        series: None,
        list: false,
        header: false,
        check: false,
        bench: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--runs" => a.runs = Some(value("--runs")?),
            "--out" => a.out = Some(PathBuf::from(value("--out")?)),
            "--series" => a.series = Some(PathBuf::from(value("--series")?)),
            "--list" => a.list = true,
            "--header" => a.header = true,
            "--check" => a.check = true,
            "--bench" => {
                let v = value("--bench")?;
                a.bench = Some(v.parse().map_err(|_| format!("--bench {v}: not a count"))?);
            }
            "-h" | "--help" => return Err(String::new()),
            _ if spec.is_none() && !arg.starts_with("--") => spec = Some(PathBuf::from(arg)),
            _ => return Err(format!("unexpected argument {arg:?}")),
        }
    }
    a.spec = spec.ok_or("no SPEC.json given")?;
    Ok(a)
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("ajfmu-run: {e}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ajfmu-run: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), String> {
    let text =
        std::fs::read_to_string(&args.spec).map_err(|e| format!("{}: {e}", args.spec.display()))?;
    let spec = Spec::parse(&text).map_err(|e| format!("{}: {e}", args.spec.display()))?;
    let controller = LoadedFmu::load(&spec.controller)?;
    let plant = LoadedFmu::load(&spec.plant)?;
    let ports = sim::Ports::new(&controller, &plant)?;
    let runs = spec
        .runs(&controller.variables, &plant.variables)
        .map_err(|e| format!("{}: {e}", args.spec.display()))?;
    if args.check {
        eprintln!("{}: {} runs, valid", args.spec.display(), runs.len());
        return Ok(());
    }
    if args.header {
        println!("{}", sim::header(&spec));
        return Ok(());
    }
    if let Some(rounds) = args.bench {
        let json = bench::bench(&spec, &runs[0], &controller, &plant, &ports, rounds)?;
        println!("{json}");
        return Ok(());
    }
    let ids = match &args.runs {
        Some(text) => spec::parse_run_ids(text, runs.len())?,
        None => (0..runs.len()).collect(),
    };
    let mut out: Box<dyn Write> = match &args.out {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?,
        )),
        None => Box::new(std::io::stdout().lock()),
    };
    let write_err = |e: std::io::Error| format!("cannot write the output: {e}");
    if args.list {
        let mut cols = vec!["run".to_string()];
        cols.extend(spec.key_names.iter().cloned());
        writeln!(out, "{}", cols.join(",")).map_err(write_err)?;
        for &id in &ids {
            let r = &runs[id];
            writeln!(out, "{},{}", r.id, r.key_values.join(",")).map_err(write_err)?;
        }
        return out.flush().map_err(write_err);
    }
    if let Some(dir) = &args.series {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    writeln!(out, "{}", sim::header(&spec)).map_err(write_err)?;
    out.flush().map_err(write_err)?;
    for &id in &ids {
        let r = &runs[id];
        let mut series = args
            .series
            .as_ref()
            .map(|_| format!("{}\n", sim::SERIES_HEADER));
        let outcome = sim::simulate(&spec, r, &controller, &plant, &ports, series.as_mut(), None);
        if let Some(message) = &outcome.message {
            eprintln!("ajfmu-run: run {id} stopped: {message}");
        }
        if let (Some(dir), Some(s)) = (&args.series, series) {
            let path = dir.join(format!("run-{id}.csv"));
            std::fs::write(&path, s).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        writeln!(out, "{}", sim::row(r, &outcome)).map_err(write_err)?;
        out.flush().map_err(write_err)?;
    }
    Ok(())
}
