//! `ajfmu-run`: the native co-simulation runner (issue 10).
//!
//!     ajfmu-run SPEC.json [--runs IDS] [--out FILE.csv] [--series DIR]
//!               [--list | --header | --check | --serve]
//!
//! Any controller and plant pair (the paper's or a generated one), coupled by variable
//! name (runner/src/sim.rs). Loads the two packaged FMUs named by the spec through the
//! `fmi` crate (each unzipped
//! once per process), checks every key of the spec against their modelDescription.xml
//! (refused before any run, naming the key), then runs the runs in id order, one fresh
//! pair of instances per run, and writes one CSV row per run (header first) to FILE.csv
//! or stdout, each row flushed when its run ends. A run that an FMU refuses records
//! `diverged_at` and the next run goes on.
//!
//! - `--runs 0,4,7-9`: only these run ids (what `scripts/sweep` sends as a batch);
//! - `--series DIR`: also DIR/run-<id>.csv, the 1 ms samples (t, θ, x, e, u, ϕ̂k, det Ĵ,
//!   σmin(Ĵ));
//! - `--list`: the run table (`run` and the key columns) without running;
//! - `--header`: the CSV header of the output (what `scripts/sweep` expects);
//! - `--check`: validate the spec and exit;
//! - `--serve`: a runner that stays alive for many batches (what `scripts/sweep` keeps on
//!   each worker, so that a batch costs neither a process start nor an unzip): writes the
//!   header once, then reads batches from stdin, one line of run ids each (the `--runs`
//!   syntax), and answers each with its rows followed by an empty line; ends at the end
//!   of stdin. The rows are the same as with `--runs`;
//! - `--bench ROUNDS`: the master's overhead per step on run 0 (runner/src/bench.rs).
//!
//! Spec and metrics: runner/src/spec.rs and runner/src/sim.rs; README, "Sweeps".

mod bench;
mod fmu;
mod json;
mod sim;
mod spec;

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use fmu::LoadedFmu;
use spec::Spec;

const USAGE: &str = "usage: ajfmu-run SPEC.json [--runs IDS] [--out FILE.csv] [--series DIR] \
                     [--list | --header | --check | --serve | --bench ROUNDS]";

struct Args {
    spec: PathBuf,
    runs: Option<String>,
    out: Option<PathBuf>,
    series: Option<PathBuf>,
    list: bool,
    header: bool,
    check: bool,
    serve: bool,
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
        serve: false,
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
            "--serve" => a.serve = true,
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
    if a.serve && a.runs.is_some() {
        return Err("--serve takes its run ids from stdin, not --runs".into());
    }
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
    let ports = sim::Ports::new(&controller, &plant, &spec)
        .map_err(|e| format!("{}: {e}", args.spec.display()))?;
    let runs = spec
        .runs(&controller.variables, &plant.variables)
        .map_err(|e| format!("{}: {e}", args.spec.display()))?;
    let noisy = runs
        .iter()
        .map(|r| ports.check_run(r))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("{}: {e}", args.spec.display()))?;
    if args.check {
        eprintln!("{}: {} runs, valid", args.spec.display(), runs.len());
        return Ok(());
    }
    if args.header {
        println!("{}", sim::header(&spec, &ports));
        return Ok(());
    }
    if let Some(rounds) = args.bench {
        let json = bench::bench(
            &spec,
            &runs[0],
            &controller,
            &plant,
            &ports,
            &noisy[0],
            rounds,
        )?;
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
    writeln!(out, "{}", sim::header(&spec, &ports)).map_err(write_err)?;
    out.flush().map_err(write_err)?;
    let batch = Batch {
        spec: &spec,
        runs: &runs,
        controller: &controller,
        plant: &plant,
        ports: &ports,
        noisy: &noisy,
        series: args.series.as_deref(),
    };
    if !args.serve {
        return batch.run(&ids, &mut out);
    }
    // --serve: one batch per line of stdin, each answered by its rows and an empty line.
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| format!("cannot read stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let ids = spec::parse_run_ids(line.trim(), runs.len())
            .map_err(|e| format!("--serve: batch {:?}: {e}", line.trim()))?;
        batch.run(&ids, &mut out)?;
        writeln!(out).map_err(write_err)?;
        out.flush().map_err(write_err)?;
    }
    Ok(())
}

/// What a batch of runs needs: the spec, its runs, the loaded FMUs.
struct Batch<'a> {
    spec: &'a Spec,
    runs: &'a [spec::Run],
    controller: &'a LoadedFmu,
    plant: &'a LoadedFmu,
    ports: &'a sim::Ports,
    /// Per run: the measurements its noise applies to ([`sim::Ports::check_run`]).
    noisy: &'a [Vec<(usize, f64)>],
    series: Option<&'a std::path::Path>,
}

impl Batch<'_> {
    /// Runs `ids` in their order, one CSV row each to `out`, flushed when its run ends.
    fn run(&self, ids: &[usize], out: &mut dyn Write) -> Result<(), String> {
        let write_err = |e: std::io::Error| format!("cannot write the output: {e}");
        for &id in ids {
            let r = &self.runs[id];
            let mut series = self
                .series
                .map(|_| format!("{}\n", self.ports.series_header()));
            let outcome = sim::simulate(
                self.spec,
                r,
                self.controller,
                self.plant,
                self.ports,
                self.noisy[id].clone(),
                series.as_mut(),
                None,
            );
            if let Some(message) = &outcome.message {
                eprintln!("ajfmu-run: run {id} stopped: {message}");
            }
            if let (Some(dir), Some(s)) = (self.series, series) {
                let path = dir.join(format!("run-{id}.csv"));
                std::fs::write(&path, s).map_err(|e| format!("{}: {e}", path.display()))?;
            }
            writeln!(out, "{}", sim::row(r, self.ports, &outcome)).map_err(write_err)?;
            out.flush().map_err(write_err)?;
        }
        Ok(())
    }
}
