//! Counters and request latencies for `/v1/metrics` (Prometheus text format).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The latencies kept for the quantiles (the most recent requests).
pub const LATENCY_WINDOW: usize = 10_000;

/// The service's counters.
#[derive(Debug, Default)]
pub struct Metrics {
    /// HTTP requests answered.
    pub requests: AtomicU64,
    /// Requests answered with a 5xx status.
    pub errors_5xx: AtomicU64,
    /// Submissions or fetches answered from a stored family.
    pub cache_hits: AtomicU64,
    /// Submissions that needed a computation (new or deduplicated).
    pub cache_misses: AtomicU64,
    /// Jobs a worker started computing.
    pub computations: AtomicU64,
    /// Submissions that joined a job already under way for the same design.
    pub deduplicated: AtomicU64,
    /// Submissions refused because the queue was full.
    pub rejected_full: AtomicU64,
    /// Sets taken from checkpoints when jobs resumed.
    pub resumed_sets: AtomicU64,
    /// Sets computed by the workers (a resumed job recomputes only its last
    /// checkpointed set and those after it).
    pub sets_computed: AtomicU64,
    latencies: Mutex<Latencies>,
}

#[derive(Debug, Default)]
struct Latencies {
    ring: Vec<f64>,
    next: usize,
}

impl Metrics {
    /// Records one request's latency in seconds.
    pub fn observe(&self, seconds: f64) {
        self.requests.fetch_add(1, Ordering::Relaxed);
        let mut l = self.latencies.lock().unwrap_or_else(|p| p.into_inner());
        if l.ring.len() < LATENCY_WINDOW {
            l.ring.push(seconds);
        } else {
            let i = l.next;
            l.ring[i] = seconds;
        }
        l.next = (l.next + 1) % LATENCY_WINDOW;
    }

    /// The `q`-quantiles (nearest rank) of the recent latencies, seconds.
    pub fn quantiles(&self, q: &[f64]) -> Vec<f64> {
        let mut v = self
            .latencies
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .ring
            .clone();
        v.sort_by(f64::total_cmp);
        q.iter()
            .map(|q| {
                if v.is_empty() {
                    return 0.0;
                }
                let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
                v[k - 1]
            })
            .collect()
    }

    /// The Prometheus text of the counters, with the queue length and the jobs by
    /// state.
    pub fn render(&self, queue: usize, jobs: &[(String, u64)], families: u64) -> String {
        let c = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let mut s = String::new();
        let mut line = |name: &str, help: &str, kind: &str, v: String| {
            s.push_str(&format!(
                "# HELP {name} {help}\n# TYPE {name} {kind}\n{v}\n"
            ));
        };
        line(
            "stmpc_http_requests_total",
            "HTTP requests answered.",
            "counter",
            format!("stmpc_http_requests_total {}", c(&self.requests)),
        );
        line(
            "stmpc_http_5xx_total",
            "Requests answered with a 5xx status.",
            "counter",
            format!("stmpc_http_5xx_total {}", c(&self.errors_5xx)),
        );
        line(
            "stmpc_cache_hits_total",
            "Submissions and fetches answered from a stored family.",
            "counter",
            format!("stmpc_cache_hits_total {}", c(&self.cache_hits)),
        );
        line(
            "stmpc_cache_misses_total",
            "Submissions that needed a computation.",
            "counter",
            format!("stmpc_cache_misses_total {}", c(&self.cache_misses)),
        );
        line(
            "stmpc_computations_total",
            "Jobs a worker started computing.",
            "counter",
            format!("stmpc_computations_total {}", c(&self.computations)),
        );
        line(
            "stmpc_deduplicated_total",
            "Submissions that joined a job under way.",
            "counter",
            format!("stmpc_deduplicated_total {}", c(&self.deduplicated)),
        );
        line(
            "stmpc_queue_full_total",
            "Submissions refused with 429.",
            "counter",
            format!("stmpc_queue_full_total {}", c(&self.rejected_full)),
        );
        line(
            "stmpc_resumed_sets_total",
            "Sets taken from checkpoints on resume.",
            "counter",
            format!("stmpc_resumed_sets_total {}", c(&self.resumed_sets)),
        );
        line(
            "stmpc_sets_computed_total",
            "Sets computed by the workers.",
            "counter",
            format!("stmpc_sets_computed_total {}", c(&self.sets_computed)),
        );
        line(
            "stmpc_queue_length",
            "Jobs waiting for a worker.",
            "gauge",
            format!("stmpc_queue_length {queue}"),
        );
        line(
            "stmpc_families",
            "Families stored.",
            "gauge",
            format!("stmpc_families {families}"),
        );
        let by_state: Vec<String> = jobs
            .iter()
            .map(|(k, v)| format!("stmpc_jobs{{state=\"{k}\"}} {v}"))
            .collect();
        line(
            "stmpc_jobs",
            "Jobs in the database by state.",
            "gauge",
            by_state.join("\n"),
        );
        let q = self.quantiles(&[0.5, 0.99]);
        line(
            "stmpc_request_seconds",
            "Latency of the most recent requests (up to 10,000).",
            "summary",
            format!(
                "stmpc_request_seconds{{quantile=\"0.5\"}} {:e}\nstmpc_request_seconds{{quantile=\"0.99\"}} {:e}",
                q[0], q[1]
            ),
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_nearest_rank() {
        let m = Metrics::default();
        for k in 1..=100 {
            m.observe(k as f64);
        }
        assert_eq!(m.quantiles(&[0.5, 0.99, 1.0]), vec![50.0, 99.0, 100.0]);
        let text = m.render(3, &[("done".into(), 2)], 2);
        assert!(text.contains("stmpc_queue_length 3"));
        assert!(text.contains("stmpc_jobs{state=\"done\"} 2"));
        assert!(text.contains("stmpc_http_requests_total 100"));
    }
}
