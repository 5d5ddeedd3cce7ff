//! A suite's three stages on threads of their own, apart from what each stage does: items
//! numbered from 0 are prepared one by one in order (a case imported), worked on by several
//! workers at once, each taking the next item prepared (a case rendered), and finished one by one
//! in order as soon as an item and those before it are worked (a case judged).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, mpsc};

/// Runs items `0..count` through `prepare` (one thread, in order), `work` (on `workers`
/// threads, at least one) and `finish` (one thread, in order); `finish`'s outputs in order.
///
/// An item holds one of `in_flight` credits (at least one) from its preparing to its finishing,
/// so that however long one item's work takes, no more items than that are held meanwhile: the
/// item `finish` waits for always holds one. `started(i)` is called as a worker takes item `i`,
/// in order. A panic in any stage makes the others stop at their next item, and comes out of
/// this function (a worker's with its own payload).
pub(super) fn in_stages<P: Send, W: Send, O: Send>(
    count: usize,
    (workers, in_flight): (usize, usize),
    mut prepare: impl FnMut(usize) -> P + Send,
    work: impl Fn(usize, P) -> W + Sync,
    mut finish: impl FnMut(usize, W) -> O + Send,
    started: impl Fn(usize) + Sync,
) -> Vec<O> {
    let (workers, in_flight) = (workers.max(1), in_flight.max(1));
    std::thread::scope(|s| {
        let (credit, credits) = mpsc::sync_channel::<()>(in_flight);
        for _ in 0..in_flight {
            credit.send(()).expect("room for every credit");
        }
        let (ahead, prepared) = mpsc::sync_channel::<(usize, P)>(0);
        s.spawn(move || {
            for i in 0..count {
                if credits.recv().is_err() || ahead.send((i, prepare(i))).is_err() {
                    break;
                }
            }
        });
        // An item's work, or the panic it ended in.
        let (behind, worked) = mpsc::sync_channel::<(usize, std::thread::Result<W>)>(workers);
        let finishing = s.spawn(move || {
            let mut waiting = BTreeMap::new();
            let mut done = Vec::with_capacity(count);
            for (i, w) in worked {
                // A worker's panic ends this stage at once, and so the others: the preparing
                // stage's next credit, and each worker's next send, find this one gone.
                let w = w.unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                waiting.insert(i, w);
                while let Some(w) = waiting.remove(&done.len()) {
                    done.push(finish(done.len(), w));
                    // Never waits: there are never more credits than `in_flight`.
                    let _ = credit.send(());
                }
            }
            done
        });
        // Each worker holds the preparing stage's receiver: when the last one ends, that
        // stage's next send fails and it ends too.
        let prepared = Arc::new(Mutex::new(prepared));
        let (work, started) = (&work, &started);
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                let (prepared, behind) = (Arc::clone(&prepared), behind.clone());
                s.spawn(move || {
                    loop {
                        let next = {
                            let prepared = prepared.lock().unwrap_or_else(|e| e.into_inner());
                            let next = prepared.recv();
                            if let Ok((i, _)) = &next {
                                started(*i);
                            }
                            next
                        };
                        let Ok((i, item)) = next else { break };
                        let w = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(i, item)));
                        let panicked = w.is_err();
                        if behind.send((i, w)).is_err() || panicked {
                            break;
                        }
                    }
                })
            })
            .collect();
        drop((prepared, behind));
        for handle in handles {
            // A worker's own panics travel as its items' work; `started` is the caller's.
            if let Err(panic) = handle.join() {
                std::panic::resume_unwind(panic);
            }
        }
        match finishing.join() {
            Ok(done) => done,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    /// `f` on a thread of its own: whether it ended (by returning or panicking) within 20 s,
    /// and whether by a panic.
    fn ends_within(f: impl FnOnce() + Send + 'static) -> Option<bool> {
        let (done, ended) = mpsc::channel();
        std::thread::spawn(move || {
            let panicked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).is_err();
            let _ = done.send(panicked);
        });
        ended.recv_timeout(Duration::from_secs(20)).ok()
    }

    #[test]
    fn items_worked_out_of_order_are_finished_in_order_each_with_its_own_work() {
        // The first items take longest: the later ones are worked first, on other workers.
        let count = 12;
        let order = Mutex::new(Vec::new());
        let out = in_stages(
            count,
            (3, 6),
            |i| i * 10,
            |i, p| {
                std::thread::sleep(Duration::from_millis(((count - i) * 5) as u64));
                order.lock().unwrap().push(i);
                (i, p + 1)
            },
            |i, (j, w)| {
                assert_eq!(i, j);
                w
            },
            |_| {},
        );
        assert_eq!(out, (0..count).map(|i| i * 10 + 1).collect::<Vec<_>>());
        let order = order.into_inner().unwrap();
        assert_ne!(order, (0..count).collect::<Vec<_>>(), "the work was done in order: the test shows nothing");
    }

    #[test]
    fn no_more_items_than_the_credits_are_held_while_one_item_takes_long() {
        let held = AtomicUsize::new(0);
        let most = AtomicUsize::new(0);
        let started = Mutex::new(Vec::new());
        in_stages(
            40,
            (2, 4),
            |_| {
                let now = held.fetch_add(1, Ordering::SeqCst) + 1;
                most.fetch_max(now, Ordering::SeqCst);
            },
            |i, _| std::thread::sleep(Duration::from_millis(if i == 0 { 200 } else { 1 })),
            |_, _| {
                held.fetch_sub(1, Ordering::SeqCst);
            },
            |i| started.lock().unwrap().push(i),
        );
        assert_eq!(most.load(Ordering::SeqCst), 4);
        assert_eq!(started.into_inner().unwrap(), (0..40).collect::<Vec<_>>(), "items started out of order");
    }

    #[test]
    fn a_panic_in_any_stage_comes_out_instead_of_hanging() {
        for stage in ["prepare", "work", "finish"] {
            let ended = ends_within(move || {
                let fail = |at: &str, i: usize| {
                    if at == stage && i == 3 {
                        panic!("{stage} fails on purpose");
                    }
                };
                in_stages(10, (2, 4), |i| fail("prepare", i), |i, _| fail("work", i), |i, _| fail("finish", i), |_| {});
            });
            assert_eq!(ended, Some(true), "a panic in {stage}: {}", if ended.is_none() { "hung" } else { "no panic" });
        }
    }
}
