//! Many instances in one process, on several threads (checklist 8: no global or static
//! mutable state; FMI 2.0.5 §2.1.5: instances are independent). 64 instances (32
//! controller + plant loops, taken in turn from every pair of harness `pairs`: the
//! paper's case 1 and each robot's; each loop with its own circle radius, and the paper's
//! with its own alpha) are created together and stepped on 8 threads, each thread taking its
//! pairs in turn step by step; every output at every step must be bit-identical to the
//! same 32 runs done one after another.

use std::collections::HashSet;

use harness::*;

const PAIRS: usize = 32;
const THREADS: usize = 8;
const STEPS: usize = 2000;

fn lp(i: usize) -> ClosedLoop {
    let pairs = pairs();
    let (ctrl, plant) = pairs[i % pairs.len()];
    let name = format!("pair{i}");
    let mut lp = if ctrl.robot.is_none() {
        ClosedLoop::new(&name, 2.0 + 0.05 * i as f64)
    } else {
        ClosedLoop::of(ctrl, plant, &name)
    };
    let radius = ctrl.scalar("circle_radius");
    lp.ctrl_parameters
        .push((radius.vr, radius.start.unwrap() * (0.5 + 0.01 * i as f64)));
    lp
}

/// The 32 runs one after another: every output of both FMUs at every step.
fn sequential() -> Vec<Vec<Sample>> {
    (0..PAIRS)
        .map(|i| {
            let mut l = lp(i);
            l.initialize();
            l.run(STEPS)
        })
        .collect()
}

#[test]
fn sixty_four_instances_on_eight_threads_match_sequential_runs() {
    let expected = sequential();
    // Every pair differs from every other (so a mix-up between instances would show).
    let distinct: HashSet<&Vec<Sample>> = expected.iter().collect();
    assert_eq!(distinct.len(), PAIRS);

    // All 64 instances exist at the same time; each thread owns 4 pairs.
    let mut loops: Vec<ClosedLoop> = (0..PAIRS).map(lp).collect();
    let mut results: Vec<Vec<Sample>> = vec![Vec::new(); PAIRS];
    std::thread::scope(|scope| {
        let per_thread = PAIRS / THREADS;
        for (chunk, out) in loops
            .chunks_mut(per_thread)
            .zip(results.chunks_mut(per_thread))
        {
            scope.spawn(move || {
                for l in chunk.iter_mut() {
                    l.initialize();
                }
                for _ in 0..STEPS {
                    for (l, r) in chunk.iter_mut().zip(out.iter_mut()) {
                        r.push(l.step());
                    }
                }
            });
        }
    });
    for (i, (got, want)) in results.iter().zip(&expected).enumerate() {
        assert_eq!(got.len(), STEPS);
        if let Some(k) = (0..STEPS).find(|&k| got[k] != want[k]) {
            panic!("pair {i}: threaded run differs from the sequential one at step {k}");
        }
    }
    // Each instance logged nothing (no errors anywhere).
    for l in &loops {
        assert!(l.ctrl.messages().is_empty() && l.plant.messages().is_empty());
    }
}

/// Instances created, used and freed on different threads than each other, in
/// parallel with other instances being created and freed.
#[test]
fn instances_move_between_threads() {
    let mut loops: Vec<ClosedLoop> = (0..8).map(lp).collect();
    for l in &mut loops {
        l.initialize();
    }
    let expected: Vec<Vec<Sample>> = {
        let mut reference: Vec<ClosedLoop> = (0..8).map(lp).collect();
        reference
            .iter_mut()
            .map(|l| {
                l.initialize();
                l.run(300)
            })
            .collect()
    };
    let mut got: Vec<Vec<Sample>> = vec![Vec::new(); 8];
    for round in 0..3 {
        // Each round hands every loop to a new thread.
        let moved: Vec<(ClosedLoop, Vec<Sample>)> = std::thread::scope(|scope| {
            let handles: Vec<_> = loops
                .drain(..)
                .enumerate()
                .map(|(i, mut l)| {
                    scope.spawn(move || {
                        // Churn: other instances (of every FMU in turn) come and go
                        // meanwhile.
                        let fmus = fmus();
                        let scratch =
                            Instance::new(&fmus[(8 * round + i) % fmus.len()], "scratch", false);
                        scratch.initialize(0.0);
                        drop(scratch);
                        let samples = l.run(100);
                        (l, samples)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (i, (l, samples)) in moved.into_iter().enumerate() {
            got[i].extend(samples);
            loops.push(l);
        }
        assert_eq!(got[0].len(), 100 * (round + 1));
    }
    assert!(
        got == expected,
        "moving instances between threads changed results"
    );
}
