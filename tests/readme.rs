//! The README's Slurm job array is the script CI submits
//! (`scripts/slurm-ci.sh` runs `scripts/slurm-array.sbatch`): the README
//! holds the file's bytes as a bash block, not a sketch of it.

#[test]
fn readme_shows_the_slurm_array_script_ci_runs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let script = std::fs::read_to_string(format!("{root}/scripts/slurm-array.sbatch")).unwrap();
    assert!(
        readme.contains(&format!("```bash\n{script}```\n")),
        "README.md's Slurm job array differs from scripts/slurm-array.sbatch: copy the file into the README's bash block"
    );
}
