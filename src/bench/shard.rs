//! Deterministic shards of a run: shard `I` of `N` owns the work units
//! (robot indices) `r` with `r mod N = I`. The assignment depends on the
//! robot index alone, never on threads or timing, and every random stream
//! already depends on (seed, robot, purpose) only, so the union of the
//! shards is the single-process run.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One shard of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based index, below `count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
    /// Where the index came from: `--shard`, `slurm`
    /// (`SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`) or `kubernetes` (`JOB_COMPLETION_INDEX` of
    /// `--shards`).
    pub source: String,
}

fn option(msg: String) -> Error {
    Error::Option(msg)
}

impl Shard {
    /// Parses `--shard I/N` (0-based `I < N`).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || {
            option(format!(
                "--shard '{s}': expected I/N with 0 ≤ I < N, e.g. 0/4"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(index, count, "--shard").map_err(|_| bad())
    }

    fn new(index: usize, count: usize, source: &str) -> Result<Shard> {
        if count == 0 || index >= count {
            return Err(option(format!(
                "shard {index} of {count}: the index must be below the count"
            )));
        }
        Ok(Shard {
            index,
            count,
            source: source.into(),
        })
    }

    /// The shard of a cluster task, from its environment (`env` looks a
    /// variable up): a Slurm array task (`SLURM_ARRAY_TASK_ID`,
    /// `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_COUNT`; arrays need not
    /// start at 0, and a stepped array such as `--array=0-6:2` is refused as
    /// it would leave robots out), else a Kubernetes Indexed Job
    /// (`JOB_COMPLETION_INDEX`, with the count from `shards`, i.e.
    /// `--shards`). `None` outside both.
    pub fn from_env(
        env: impl Fn(&str) -> Option<String>,
        shards: Option<usize>,
    ) -> Result<Option<Shard>> {
        let num = |k: &str| -> Result<Option<usize>> {
            env(k)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| option(format!("{k}='{v}' is not a whole number")))
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let missing = |k: &str| option(format!("SLURM_ARRAY_TASK_ID is set but {k} is not"));
            let min =
                num("SLURM_ARRAY_TASK_MIN")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_MIN"))?;
            let count =
                num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_COUNT"))?;
            if let (Some(max), Some(step)) =
                (num("SLURM_ARRAY_TASK_MAX")?, num("SLURM_ARRAY_TASK_STEP")?)
                && (step != 1 || max + 1 != min + count)
            {
                return Err(option(format!(
                    "the Slurm array {min}-{max}:{step} has {count} tasks that are not consecutive: use --array=0-{}",
                    count.saturating_sub(1)
                )));
            }
            let index = id.checked_sub(min).ok_or_else(|| {
                option(format!(
                    "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
                ))
            })?;
            return Self::new(index, count, "slurm")
                .map_err(|_| {
                    option(format!(
                        "shard {index} of {count} from the environment (SLURM_ARRAY_TASK_ID={id}, SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_COUNT={count}): the task index must be below the count"
                    ))
                })
                .map(Some);
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let count = shards.ok_or_else(|| {
                option("JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): give the job's completions as --shards N".into())
            })?;
            return Self::new(index, count, "kubernetes")
                .map_err(|_| {
                    option(format!(
                        "shard {index} of {count} (JOB_COMPLETION_INDEX={index}, --shards {count}): the index must be below the count"
                    ))
                })
                .map(Some);
        }
        Ok(None)
    }

    /// Whether this shard owns robot `r`.
    pub fn owns(&self, r: u64) -> bool {
        r % self.count as u64 == self.index as u64
    }

    /// The robots of `0..robots` this shard owns, in order.
    pub fn robots(&self, robots: usize) -> Vec<u64> {
        (0..robots as u64).filter(|&r| self.owns(r)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn shards_partition_the_robots() {
        let mut seen = vec![0; 23];
        for i in 0..4 {
            for r in Shard::parse(&format!("{i}/4")).unwrap().robots(23) {
                seen[r as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
        // More shards than robots: the extra shards own nothing.
        assert!(Shard::parse("7/8").unwrap().robots(5).is_empty());
    }

    #[test]
    fn bad_shards_are_errors() {
        for s in ["4/4", "1", "a/2", "1/0", "-1/3", "1/2/3"] {
            let e = Shard::parse(s).unwrap_err().to_string();
            assert!(e.contains("--shard"), "{s}: {e}");
        }
    }

    #[test]
    fn slurm_arrays_need_not_start_at_zero() {
        let s = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_MIN", "5"),
                ("SLURM_ARRAY_TASK_MAX", "8"),
                ("SLURM_ARRAY_TASK_STEP", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            None,
        )
        .unwrap()
        .unwrap();
        assert_eq!((s.index, s.count, s.source.as_str()), (2, 4, "slurm"));
        let stepped = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "6"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            None,
        );
        assert!(stepped.unwrap_err().to_string().contains("not consecutive"));
        // An index out of range names the variables it came from.
        let out = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ]),
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            out.contains("SLURM_ARRAY_TASK_ID=7, SLURM_ARRAY_TASK_MIN=0, SLURM_ARRAY_TASK_COUNT=2"),
            "{out}"
        );
        let partial = Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "2")]), None);
        assert!(
            partial
                .unwrap_err()
                .to_string()
                .contains("SLURM_ARRAY_TASK_MIN")
        );
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_count() {
        let s = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), Some(5))
            .unwrap()
            .unwrap();
        assert_eq!((s.index, s.count, s.source.as_str()), (3, 5, "kubernetes"));
        let e = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), None).unwrap_err();
        assert!(e.to_string().contains("--shards"));
        let e = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "5")]), Some(5)).unwrap_err();
        assert!(
            e.to_string().contains("JOB_COMPLETION_INDEX=5, --shards 5"),
            "{e}"
        );
        assert_eq!(Shard::from_env(env(&[]), Some(5)).unwrap(), None);
    }
}
