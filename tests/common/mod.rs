//! Helpers shared by the end-to-end tests: running the `fspa` binary, temporary folders, and the
//! independent Python checkers (reached through `FSPA_PYTHON`, which `tests/run.sh` sets up).
#![allow(dead_code)]

pub mod elastica;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A temporary folder removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("fspa-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `fspa` with `args`.
pub fn fspa(args: &[&str]) -> Output {
    fspa_env(args, &[])
}

/// Runs `fspa` with `args` and the environment variables `env` set.
pub fn fspa_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fspa"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(root())
        .output()
        .expect("run fspa")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts success and returns stdout.
pub fn ok(o: Output) -> String {
    assert!(o.status.success(), "fspa failed ({:?}):\n{}", o.status.code(), stderr(&o));
    stdout(&o)
}

/// The Python interpreter with the reference packages installed.
pub fn python() -> String {
    std::env::var("FSPA_PYTHON").unwrap_or_else(|_| {
        panic!("FSPA_PYTHON is not set: run the test suite with `sh tests/run.sh`, which installs the Python checkers")
    })
}

/// Runs a checker script from tests/python with `args`; asserts success, returns stdout.
pub fn py(script: &str, args: &[&str]) -> String {
    let o =
        Command::new(python()).arg(root().join("tests/python").join(script)).args(args).output().expect("run python");
    assert!(
        o.status.success(),
        "{script} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs a Python script given by its path with `args`; asserts success, returns stdout.
pub fn py_path(script: &Path, args: &[&str]) -> String {
    let o = Command::new(python()).arg(script).args(args).output().expect("run python");
    assert!(
        o.status.success(),
        "{} failed:\n{}\n{}",
        script.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Writes a scene file into `dir` and returns its path.
pub fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Every regular file below `dir`, relative, sorted.
pub fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    fn walk(base: &Path, d: &Path, out: &mut Vec<PathBuf>) {
        if let Ok(rd) = std::fs::read_dir(d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() {
                    walk(base, &p, out);
                } else {
                    out.push(p.strip_prefix(base).unwrap().to_path_buf());
                }
            }
        }
    }
    walk(dir, dir, &mut out);
    out.sort();
    out
}

pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// A CSV file fspa wrote, read by its header: every row must have one cell per header name
/// (a row with more or fewer cells fails the test), `#` lines are comments.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
        let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(
                r.len(),
                header.len(),
                "{}: row {} has {} cells for {} columns {header:?}",
                path.display(),
                i + 1,
                r.len(),
                header.len()
            );
        }
        Csv { header, rows }
    }

    /// The index of the column named `name` (the test fails when there is none).
    pub fn index(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.header))
    }

    /// The cell of row `row` in column `name`.
    pub fn cell(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.index(name)]
    }

    /// Column `name` as numbers (NaN for an empty cell).
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        let i = self.index(name);
        self.rows.iter().map(|r| r[i].parse().unwrap_or(f64::NAN)).collect()
    }

    /// Column `name` at the row whose column `key` reads `value`.
    pub fn at(&self, key: &str, value: &str, name: &str) -> f64 {
        let (k, i) = (self.index(key), self.index(name));
        let row = self.rows.iter().find(|r| r[k] == value).unwrap_or_else(|| panic!("no row with {key} = {value}"));
        row[i].parse().unwrap_or(f64::NAN)
    }
}

/// Whether the job sheet's browser checks can run: Debian's Chromium at /usr/bin/chromium.
/// When tests/run.sh could not install it, it says why (FSPA_CHROMIUM_SKIP) and the checks are
/// reported as skipped; a missing browser without that explanation fails the test.
pub fn browser() -> bool {
    installed("/usr/bin/chromium", "FSPA_CHROMIUM_SKIP", "the job sheet's browser checks", "Debian's chromium")
}

/// Whether the external tool at `path` is there; where tests/run.sh could not install it, it
/// says why in `skip_var` and the checks (`what`) are reported as skipped; a missing tool
/// without that explanation fails the test.
pub fn installed(path: &str, skip_var: &str, what: &str, package: &str) -> bool {
    if Path::new(path).exists() {
        return true;
    }
    match std::env::var(skip_var) {
        Ok(why) => {
            eprintln!("SKIPPED: {what}: {why}");
            println!("SKIPPED: {what}: {why}");
            false
        }
        Err(_) => panic!("{path} is missing: run the suite with `sh tests/run.sh`, which installs {package}"),
    }
}

/// Runs the job sheet's checks (tests/python/check_jobsheet.py) on `page`, expecting these
/// sections; in a browser too when there is one. Returns the checker's JSON.
pub fn check_jobsheet(page: &Path, sections: &[&str], viewer: bool) -> serde_json::Value {
    let sections = sections.join(",");
    let mut args = vec![page.to_str().expect("utf-8 path"), "--sections", &sections];
    if browser() {
        args.push("--browser");
        if viewer {
            args.push("--viewer");
        }
    }
    let out = py("check_jobsheet.py", &args);
    serde_json::from_str(out.trim()).expect("the checker prints JSON")
}
