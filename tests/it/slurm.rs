//! The real-cluster test: `tests/slurm/run.sh` brings up a single-node Slurm
//! (munged, slurmctld, slurmd from a generated configuration; all stopped
//! again), submits a 4-task array of the SCARA scenario and its dependent
//! merge job with `deploy/slurm/submit.sh`, and compares the merged outputs
//! with a single-process run byte for byte. It needs root; it skips saying
//! so otherwise, and fails instead under `CI=true`.

#[test]
fn a_slurm_array_and_its_merge_job_equal_one_process() {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/run.sh");
    let status = std::process::Command::new("bash")
        .arg(&script)
        .arg(env!("CARGO_BIN_EXE_bench"))
        .env("CALBENCH_PLAN_CACHE", "off")
        .status()
        .expect("run tests/slurm/run.sh");
    assert!(status.success(), "{} failed ({status})", script.display());
}
