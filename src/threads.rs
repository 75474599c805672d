//! How many threads candle's CPU kernels get, chosen per command instead of inherited.
//!
//! candle 0.11 splits its work three ways: convolutions `par_iter` on the current rayon pool,
//! matmuls ask gemm for `RAYON_NUM_THREADS` (default: the physical cores) parts, and large
//! element-wise ops use a spinning "barrier pool" sized once from `CANDLE_NUM_THREADS` (else
//! `RAYON_NUM_THREADS`). Left alone, every parallel run of an experiment asks for all the cores
//! at once, and on a busy machine the spinning workers fight the other processes for them.
//! [`set_process_threads`] fixes the two environment variables before anything starts, and
//! [`run_on`] runs a computation on its own rayon pool of the chosen size.

use std::num::NonZeroUsize;

/// The environment variable that overrides every choice here (a positive thread count).
pub const THREADS_ENV: &str = "HIIRL_THREADS";

/// The cores this process may use (1 if the system does not say).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, NonZeroUsize::get)
}

/// Most threads `HIIRL_THREADS` (and `bench --threads`) may ask for: thousands of threads on a
/// few cores only cost time and memory.
pub const THREADS_MAX: usize = 1024;

/// `HIIRL_THREADS`, if it holds an integer from 1 to [`THREADS_MAX`] (see [`check_env`]).
pub fn env_override() -> Option<usize> {
    std::env::var(THREADS_ENV)
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .filter(|n| (1..=THREADS_MAX).contains(n))
}

/// Refuse a `HIIRL_THREADS` that is set but not an integer from 1 to [`THREADS_MAX`], rather
/// than silently using the default (called once at start-up).
pub fn check_env() -> Result<(), String> {
    match std::env::var_os(THREADS_ENV) {
        None => Ok(()),
        Some(_) if env_override().is_some() => Ok(()),
        Some(v) => Err(format!(
            "{THREADS_ENV} = `{}` is not a thread count: give an integer from 1 to {THREADS_MAX}, or unset it",
            v.to_string_lossy().escape_debug()
        )),
    }
}

/// What the threads are for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Use {
    /// Each of `jobs` runs of an experiment at once: an equal share of the cores, at least one.
    Experiment {
        /// Runs in parallel.
        jobs: usize,
    },
    /// Training behind the teaching TUI: every core but one, which the UI thread keeps (so a
    /// frame never waits for a convolution), and at least one.
    Teach,
    /// One run (`replay`, `bench`): one thread. The nets are small enough that more threads
    /// gained at most 1.4x on an idle 2-core machine and lost 2-3x beside one other busy
    /// process (docs/performance.md, "Threads"); `HIIRL_THREADS` gives a run more.
    Single,
}

/// The threads for `use_` on `cores` cores.
pub fn share(use_: Use, cores: usize) -> usize {
    let cores = cores.max(1);
    match use_ {
        Use::Experiment { jobs } => (cores / jobs.max(1)).max(1),
        Use::Teach => cores.saturating_sub(1).max(1),
        Use::Single => 1,
    }
}

/// The threads for `use_` on this machine: `HIIRL_THREADS` if set, else [`share`] of [`cores`].
pub fn choose(use_: Use) -> usize {
    env_override().unwrap_or_else(|| share(use_, cores()))
}

/// Tell candle's matmul split and its element-wise barrier pool to use `n` threads, by setting
/// `RAYON_NUM_THREADS` and `CANDLE_NUM_THREADS` (the pool reads them once, at its first use).
///
/// Call it at the start of `main`, before any other thread exists: changing the environment
/// while another thread reads it is a data race.
pub fn set_process_threads(n: usize) {
    let n = n.max(1).to_string();
    std::env::set_var("RAYON_NUM_THREADS", &n);
    std::env::set_var("CANDLE_NUM_THREADS", &n);
}

/// A thread pool could not be started (the system refused a thread).
#[derive(Debug, thiserror::Error)]
#[error("cannot start {threads} worker threads: {source}")]
pub struct ThreadsError {
    /// The threads asked for.
    pub threads: usize,
    /// rayon's reason.
    #[source]
    pub source: rayon::ThreadPoolBuildError,
}

/// Make this thread's float arithmetic flush subnormal results and operands to zero (x86-64's
/// MXCSR flags FTZ and DAZ; elsewhere nothing). A subnormal takes the CPU's slow path, up to
/// a hundred times a normal operation, and the nets' gradients of states the policy hardly
/// reaches fall below f32's normal range: one state-cnn run on parking spent 77% of its time
/// in a gemm fed such numbers (docs/results/README.md). What they carry is below any
/// tolerance here. MXCSR is per thread: every thread that trains calls this.
pub fn flush_subnormals() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr and ldmxcsr read and write this thread's SSE control word only; the
        // word written is the one read with two mode bits set (FTZ 0x8000, DAZ 0x0040).
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= 0x8040;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly));
        }
    }
}

/// A rayon pool of `n` threads (at least one) named `name`, each flushing subnormals
/// ([`flush_subnormals`]): candle's parallel loops inside its [`rayon::ThreadPool::install`]
/// use at most those threads.
pub fn pool(n: usize, name: &str) -> Result<rayon::ThreadPool, ThreadsError> {
    let threads = n.max(1);
    let name = name.to_string();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(move |_| name.clone())
        .start_handler(|_| flush_subnormals())
        .build()
        .map_err(|source| ThreadsError { threads, source })
}

/// rayon's global pool (where candle's parallel loops run outside any [`pool`]) with `n`
/// threads that flush subnormals; nothing if it was already started.
pub fn global_pool(n: usize) {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(n.max(1))
        .start_handler(|_| flush_subnormals())
        .build_global();
}

/// Run `f` on a [`pool`] of `n` threads named `name` (the caller waits; a panic in `f` is
/// re-raised here), or on the calling thread with candle's own pools if the system refuses
/// the threads, so the work still gets done.
pub fn run_on<R: Send>(n: usize, name: &str, f: impl FnOnce() -> R + Send) -> R {
    match pool(n, name) {
        Ok(pool) => pool.install(f),
        Err(_) => {
            flush_subnormals();
            f()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_are_positive_and_never_exceed_the_cores() {
        for cores in 1..=16 {
            for jobs in 1..=20 {
                let t = share(Use::Experiment { jobs }, cores);
                assert!(t >= 1);
                assert!(
                    t * jobs <= cores.max(jobs),
                    "{cores} cores, {jobs} jobs: {t}"
                );
            }
            assert_eq!(share(Use::Experiment { jobs: cores }, cores), 1);
            assert_eq!(share(Use::Experiment { jobs: 1 }, cores), cores);
            assert_eq!(share(Use::Teach, cores), (cores - 1).max(1));
            assert_eq!(share(Use::Single, cores), 1);
        }
        assert_eq!(
            share(Use::Experiment { jobs: 0 }, 4),
            4,
            "zero jobs counts as one"
        );
        assert_eq!(share(Use::Teach, 0), 1, "zero cores counts as one");
    }

    #[test]
    fn a_pools_threads_flush_subnormals_to_zero() {
        let tiny = f32::MIN_POSITIVE;
        let half = run_on(1, "hiirl-test-ftz", || std::hint::black_box(tiny) / 2.0);
        #[cfg(target_arch = "x86_64")]
        assert_eq!(half, 0.0, "a subnormal result was kept");
        #[cfg(not(target_arch = "x86_64"))]
        assert!(half > 0.0, "flush_subnormals does nothing here");
        // A thread that did not ask keeps them (the flags are per thread).
        let kept = std::thread::spawn(move || std::hint::black_box(tiny) / 2.0)
            .join()
            .unwrap();
        assert!(kept > 0.0 && kept < tiny);
    }

    #[test]
    fn run_on_runs_on_a_pool_of_that_size_with_that_name() {
        let (n, name) = run_on(3, "hiirl-test-pool", || {
            (
                rayon::current_num_threads(),
                std::thread::current().name().map(str::to_string),
            )
        });
        assert_eq!(n, 3);
        assert_eq!(name.as_deref(), Some("hiirl-test-pool"));
        let one = run_on(0, "hiirl-test-pool", rayon::current_num_threads);
        assert_eq!(one, 1, "zero threads asks for one");
    }
}
