//! Running cases so that a panic or a hang is a finding, not the end of the test.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::fmt;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex, Once};
use std::thread;
use std::time::{Duration, Instant};

/// How a case ended.
#[derive(Debug)]
pub enum Ending<O> {
    /// It returned its outcome.
    Returned { outcome: O, took: Duration },
    /// It panicked: the panic's message, and its place (`file:line`) when known.
    Panicked {
        message: String,
        place: Option<String>,
        took: Duration,
    },
    /// Still running after the time limit (its worker is left behind, detached).
    Hung { limit: Duration },
    /// Never started: every worker was held by a hung case.
    NotRun,
}

impl<O> Ending<O> {
    /// How long the case took, if it finished.
    pub fn took(&self) -> Option<Duration> {
        match self {
            Ending::Returned { took, .. } | Ending::Panicked { took, .. } => Some(*took),
            Ending::Hung { .. } | Ending::NotRun => None,
        }
    }

    /// The outcome, or what the machinery saw instead (a panic, a hang, no run) as a
    /// finding's text.
    pub fn outcome(self) -> Result<O, String> {
        match self {
            Ending::Returned { outcome, .. } => Ok(outcome),
            Ending::Panicked { message, place, .. } => Err(match place {
                Some(at) => format!("panic at {at}: {message}"),
                None => format!("panic: {message}"),
            }),
            Ending::Hung { limit } => Err(format!(
                "hang: still running after {} s",
                limit.as_secs_f64()
            )),
            Ending::NotRun => Err("never ran: every worker was held by a hung case".into()),
        }
    }
}

/// Every case's ending, in case order whatever the workers' timing.
#[derive(Debug)]
pub struct Run<O> {
    pub workers: usize,
    pub endings: Vec<Ending<O>>,
}

impl<O> Run<O> {
    /// Every case's outcome, a panic, hang or case never run made one by `failed` (from its
    /// finding's text); and the slowest finished case, (its time, its index), if any.
    pub fn outcomes(self, failed: impl Fn(String) -> O) -> (Vec<O>, Option<(Duration, usize)>) {
        let mut slowest: Option<(Duration, usize)> = None;
        let mut outcomes = Vec::with_capacity(self.endings.len());
        for (i, ending) in self.endings.into_iter().enumerate() {
            if let Some(t) = ending
                .took()
                .filter(|t| slowest.is_none_or(|(s, _)| *t > s))
            {
                slowest = Some((t, i));
            }
            outcomes.push(ending.outcome().unwrap_or_else(&failed));
        }
        (outcomes, slowest)
    }
}

thread_local! {
    /// Set on the workers: their panics are the cases' and are reported as findings.
    static CASE_THREAD: Cell<bool> = const { Cell::new(false) };
    /// The place of the last panic on this thread (kept by the hook for the report).
    static PANIC_PLACE: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// On the workers a panic is a finding, reported with the rest at the end: the hook keeps
/// its place and none of its noise, and still reports any other thread's (another test's).
fn hush_case_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if CASE_THREAD.with(Cell::get) {
                let place = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()));
                PANIC_PLACE.with(|p| *p.borrow_mut() = place);
            } else {
                previous(info)
            }
        }));
    });
}

fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic without a message)".into())
}

/// Hangs beyond which no worker is started in a hung one's place: the cases left are
/// reported as not run (each hang is a finding already; a test of thousands of hangs would
/// otherwise take hours).
const MAX_HANGS_REPLACED: usize = 32;

/// What the workers share: the cases, the next one to take, and per worker the case it is
/// running and since when (for the hang watch).
struct Pool<C, F> {
    cases: Arc<Vec<C>>,
    case: F,
    next: AtomicUsize,
    running: Mutex<Vec<Option<(usize, Instant)>>>,
    live: AtomicUsize,
}

/// Counts a worker out however it ends.
struct Leaving<'a>(&'a AtomicUsize);

impl Drop for Leaving<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

fn start_worker<C, O, F>(pool: &Arc<Pool<C, F>>, tx: &mpsc::Sender<(usize, Ending<O>)>)
where
    C: Send + Sync + 'static,
    O: Send + 'static,
    F: Fn(&C) -> O + Send + Sync + 'static,
{
    let w = {
        let mut running = pool.running.lock().unwrap();
        running.push(None);
        running.len() - 1
    };
    pool.live.fetch_add(1, Ordering::SeqCst);
    let (pool, tx) = (pool.clone(), tx.clone());
    // Detached: a hung case's thread is left behind when the test reports it.
    thread::spawn(move || {
        let _leaving = Leaving(&pool.live);
        CASE_THREAD.with(|c| c.set(true));
        loop {
            let i = pool.next.fetch_add(1, Ordering::Relaxed);
            let Some(c) = pool.cases.get(i) else { break };
            let t0 = Instant::now();
            pool.running.lock().unwrap()[w] = Some((i, t0));
            let ending = match panic::catch_unwind(AssertUnwindSafe(|| (pool.case)(c))) {
                Ok(outcome) => Ending::Returned {
                    outcome,
                    took: t0.elapsed(),
                },
                Err(payload) => Ending::Panicked {
                    message: panic_message(&*payload),
                    place: PANIC_PLACE.with(|p| p.borrow_mut().take()),
                    took: t0.elapsed(),
                },
            };
            pool.running.lock().unwrap()[w] = None;
            if tx.send((i, ending)).is_err() {
                break;
            }
        }
    });
}

/// Records case `i`'s ending unless it has one (a hang's late answer is ignored); 1 if new.
fn settle<O>(endings: &mut [Option<Ending<O>>], i: usize, e: Ending<O>) -> usize {
    if endings[i].is_some() {
        return 0;
    }
    endings[i] = Some(e);
    1
}

/// Runs `case` on every one of `cases`, on worker threads (up to 8), each under
/// `catch_unwind`. A case still running after `limit` is reported as a hang rather than
/// waited for (its late answer, if one comes, is ignored), and a new worker takes the hung
/// one's place, so that one hang does not keep the other cases from running.
pub fn run_cases<C, O, F>(cases: Arc<Vec<C>>, limit: Duration, case: F) -> Run<O>
where
    C: Send + Sync + 'static,
    O: Send + 'static,
    F: Fn(&C) -> O + Send + Sync + 'static,
{
    hush_case_panics();
    let n = cases.len();
    let workers = thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(1, 8);
    let pool = Arc::new(Pool {
        cases,
        case,
        next: AtomicUsize::new(0),
        running: Mutex::new(Vec::new()),
        live: AtomicUsize::new(0),
    });
    let (tx, rx) = mpsc::channel::<(usize, Ending<O>)>();
    for _ in 0..workers {
        start_worker(&pool, &tx);
    }

    let mut endings: Vec<Option<Ending<O>>> = (0..n).map(|_| None).collect();
    let mut settled = 0;
    let mut hangs = 0;
    while settled < n {
        if let Ok((i, e)) = rx.recv_timeout(Duration::from_millis(200)) {
            settled += settle(&mut endings, i, e);
        }
        let (newly_hung, held) = {
            let running = pool.running.lock().unwrap();
            let mut newly_hung = 0;
            for &(i, since) in running.iter().flatten() {
                if since.elapsed() > limit {
                    newly_hung += settle(&mut endings, i, Ending::Hung { limit });
                }
            }
            let held = running
                .iter()
                .flatten()
                .filter(|(i, _)| matches!(endings[*i], Some(Ending::Hung { .. })))
                .count();
            (newly_hung, held)
        };
        settled += newly_hung;
        for _ in 0..newly_hung {
            hangs += 1;
            if hangs <= MAX_HANGS_REPLACED {
                start_worker(&pool, &tx);
            }
        }
        // No worker left to answer (each ended or is held by a hang): take what they sent
        // before they left; nothing more will come.
        if pool.live.load(Ordering::SeqCst) <= held {
            while let Ok((i, e)) = rx.try_recv() {
                settle(&mut endings, i, e);
            }
            break;
        }
    }
    Run {
        workers,
        endings: endings
            .into_iter()
            .map(|e| e.unwrap_or(Ending::NotRun))
            .collect(),
    }
}

/// What went wrong in a test's cases, each with its case's label; the test fails at the end
/// with all of them, not at the first.
#[derive(Debug, Default)]
pub struct Findings(Vec<String>);

impl Findings {
    pub fn new() -> Findings {
        Findings::default()
    }

    pub fn note(&mut self, case: impl fmt::Display, what: impl fmt::Display) {
        self.0.push(format!("{case}: {what}"));
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Fails the test listing every finding, if there is any.
    pub fn assert_none(&self) {
        assert!(
            self.0.is_empty(),
            "{} findings:\n{}",
            self.0.len(),
            self.0.join("\n")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panics_and_hangs_are_endings_in_case_order() {
        let cases = Arc::new(vec![1u64, 0, 2, 3000]);
        let run = run_cases(cases, Duration::from_millis(500), |&c: &u64| {
            assert!(c != 0, "zero");
            thread::sleep(Duration::from_millis(c));
            c * 10
        });
        let mut e = run.endings.into_iter();
        assert_eq!(e.next().unwrap().outcome(), Ok(10));
        let panicked = e.next().unwrap().outcome().unwrap_err();
        assert!(
            panicked.starts_with("panic at ") && panicked.ends_with(": zero"),
            "{panicked}"
        );
        assert_eq!(e.next().unwrap().outcome(), Ok(20));
        assert_eq!(
            e.next().unwrap().outcome(),
            Err("hang: still running after 0.5 s".to_string())
        );
    }

    #[test]
    fn a_hung_worker_is_replaced_so_that_the_cases_after_it_still_run() {
        // More hangs than any pool has workers, then two quick cases.
        let cases: Vec<u64> = [5000; 9].into_iter().chain([1, 2]).collect();
        let run = run_cases(Arc::new(cases), Duration::from_millis(200), |&c: &u64| {
            thread::sleep(Duration::from_millis(c));
            c
        });
        let hung = run
            .endings
            .iter()
            .filter(|e| matches!(e, Ending::Hung { .. }));
        assert_eq!(hung.count(), 9);
        let mut quick = run.endings.into_iter().skip(9).map(Ending::outcome);
        assert_eq!(quick.next(), Some(Ok(1)));
        assert_eq!(quick.next(), Some(Ok(2)));
    }

    #[test]
    fn findings_name_their_case() {
        let mut f = Findings::new();
        assert!(f.is_empty());
        f.note("box_mass = -1e0", "accepted a value no robot has");
        assert_eq!(f.len(), 1);
        let e = panic::catch_unwind(|| f.assert_none()).unwrap_err();
        assert_eq!(
            panic_message(&*e),
            "1 findings:\nbox_mass = -1e0: accepted a value no robot has"
        );
    }
}
