//! The tests' peers: independent tools that read or check what twin writes.
//!
//! The Python peers (numpy, allantools, pyarrow, jsonschema, sarpy with sarkit and lxml, pin,
//! gprMax with h5py, and the `rerun` CLI of rerun-sdk) are provisioned by the tests themselves: on first use a virtual environment
//! is made at `<target>/twin-peers/venv` and the pinned versions of
//! `tests/peers/requirements.txt` are pip-installed into it (needs `python3` with `venv`
//! and the package index, a few minutes once). A stamp in the venv holds the
//! requirements' hash, so a changed requirements file provisions again. Many tests, threads
//! and test binaries may ask at once: one provisions, under a file lock, the others wait.
//!
//! `TWIN_PYTHON=/path/to/python` uses that interpreter instead (no venv is made; the
//! modules a check needs must import, or the check fails). A peer that cannot be had fails
//! the test that needs it, with what is missing and how to get it. The only way to skip a
//! peer check is to say so: `TWIN_SKIP_PEERS=1` (every peer) or a comma list of peer
//! names (`numpy,scipy,allantools,pyarrow,jsonschema,sarpy,sarkit,lxml,rerun,toppra,pin,h5py,
//! gprMax,check_urdf`).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Where the Python peers are.
#[derive(Debug)]
pub struct Peers {
    /// The interpreter with the peer modules.
    pub python: PathBuf,
    /// The `rerun` CLI of its rerun-sdk.
    pub rerun: PathBuf,
}

/// Run the Python `code` with `python`, `input` (JSON) on its stdin, and return its stdout;
/// fails the test, with the script's stderr, when it does not succeed.
pub fn run_python(python: &Path, code: &str, input: &serde_json::Value) -> Vec<u8> {
    let mut child = Command::new(python)
        .args(["-c", code])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "python peer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The rerun-sdk version the `rerun` crate writes (`rerun --version` must say it).
pub const RERUN_VERSION: &str = "0.36.3";

/// The opt-out variable.
const SKIP_VAR: &str = "TWIN_SKIP_PEERS";

/// Print past the test harness's output capture (a skip must be seen).
fn say(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// True (and says so) when `TWIN_SKIP_PEERS` opts out of any of `names`.
pub fn skipped(names: &[&str]) -> bool {
    let Ok(v) = std::env::var(SKIP_VAR) else {
        return false;
    };
    let list: Vec<&str> = v
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    let all = list.iter().any(|s| matches!(*s, "1" | "all" | "true"));
    let hit: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| all || list.contains(n))
        .collect();
    if hit.is_empty() {
        return false;
    }
    let test = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    say(&format!(
        "SKIPPED peer check ({}) in {test}: {SKIP_VAR}={v}",
        hit.join(", ")
    ));
    true
}

/// The Python peers for a check that uses the modules `modules` (peer names as in
/// `TWIN_SKIP_PEERS`: "numpy", "allantools", "pyarrow", "jsonschema", "sarpy", "sarkit",
/// "lxml", "rerun"); `None`
/// when the user opted out of one of them. Panics (fails the test) when they cannot be
/// had.
pub fn python(modules: &[&str]) -> Option<&'static Peers> {
    if skipped(modules) {
        return None;
    }
    static PEERS: OnceLock<Result<Peers, String>> = OnceLock::new();
    let peers = match PEERS.get_or_init(provision) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    if std::env::var_os("TWIN_PYTHON").is_some() {
        check_modules(peers, modules);
    }
    if modules.contains(&"rerun") {
        check_rerun(peers);
    }
    Some(peers)
}

/// A peer program that is not pip-installable (`check_urdf`, from Debian's
/// liburdfdom-tools), looked up on PATH; `None` when opted out. Panics with `install`
/// (how to get it) when it is missing.
pub fn program(name: &str, install: &str) -> Option<PathBuf> {
    if skipped(&[name]) {
        return None;
    }
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    });
    match found {
        Some(p) => Some(p),
        None => panic!(
            "the test peer `{name}` is not installed (not on PATH): {install}; \
             or set {SKIP_VAR}={name} to skip its check"
        ),
    }
}

/// The fix appended to every provisioning failure.
fn hint() -> String {
    format!(
        "Fix: install CPython 3 with venv and pip (Debian: `apt-get install python3 python3-venv`) \
         and let the tests reach the Python package index; or set TWIN_PYTHON=/path/to/python \
         with the packages of {} installed; or set {SKIP_VAR}=1 to skip the peer checks.",
        requirements().display()
    )
}

/// The checked-in requirements file.
pub fn requirements() -> PathBuf {
    let p = super::repo().join("tests/peers/requirements.txt");
    p.canonicalize().unwrap_or(p)
}

/// The cargo target directory: `CARGO_TARGET_DIR` when set (absolute) at run time, else
/// the ancestor of this test executable (`<target>/release/deps/NAME`) that holds
/// cargo's `CACHEDIR.TAG`, else the one two above `deps`.
pub fn target_dir() -> Result<PathBuf, String> {
    if let Some(d) = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from)
        && d.is_absolute()
    {
        return Ok(d);
    }
    let exe = std::env::current_exe().map_err(|e| format!("no test executable path: {e}"))?;
    if let Some(d) = exe.ancestors().find(|d| d.join("CACHEDIR.TAG").is_file()) {
        return Ok(d.to_path_buf());
    }
    exe.ancestors()
        .find(|d| d.file_name().is_some_and(|n| n == "deps"))
        .and_then(|deps| deps.parent()?.parent())
        .map(Path::to_path_buf)
        .ok_or_else(|| format!("cannot find the target directory above {}", exe.display()))
}

/// FNV-1a (64 bit): a hash that is the same on every toolchain.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Run a command, returning its output or a message naming it.
fn run(cmd: &mut Command, what: &str) -> Result<std::process::Output, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("{what}: cannot run {:?}: {e}", cmd.get_program()))?;
    if out.status.success() {
        Ok(out)
    } else {
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let tail: Vec<&str> = text.lines().rev().take(25).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        Err(format!(
            "{what} failed ({}):\n{}",
            out.status,
            tail.join("\n")
        ))
    }
}

fn provision() -> Result<Peers, String> {
    provision_inner().map_err(|e| format!("test peers unavailable: {e}\n{}", hint()))
}

fn provision_inner() -> Result<Peers, String> {
    if let Some(py) = std::env::var_os("TWIN_PYTHON").map(PathBuf::from) {
        return existing_python(py);
    }
    let req_path = requirements();
    let req =
        std::fs::read(&req_path).map_err(|e| format!("cannot read {}: {e}", req_path.display()))?;
    let stamp_text = format!("{:016x}\n", fnv1a(&req));
    let root = target_dir()?.join("twin-peers");
    let venv = root.join("venv");
    let stamp = venv.join("twin-peers.stamp");
    let peers = Peers {
        python: venv.join("bin/python"),
        rerun: venv.join("bin/rerun"),
    };
    let fresh = || {
        std::fs::read_to_string(&stamp).is_ok_and(|s| s == stamp_text)
            && peers.python.is_file()
            && peers.rerun.is_file()
    };
    std::fs::create_dir_all(&root).map_err(|e| format!("cannot create {}: {e}", root.display()))?;
    let lock_path = root.join("lock");
    let lock = std::fs::File::create(&lock_path)
        .map_err(|e| format!("cannot create {}: {e}", lock_path.display()))?;
    // Other test binaries wait here while one provisions; the lock goes with the file.
    lock.lock()
        .map_err(|e| format!("cannot lock {}: {e}", lock_path.display()))?;
    if fresh() {
        return Ok(peers);
    }
    let t0 = std::time::Instant::now();
    say(&format!(
        "twin-peers: provisioning {} from {} (once; a few minutes)...",
        venv.display(),
        req_path.display()
    ));
    if venv.exists() {
        std::fs::remove_dir_all(&venv)
            .map_err(|e| format!("cannot remove the stale {}: {e}", venv.display()))?;
    }
    run(
        Command::new("python3").args(["-m", "venv"]).arg(&venv),
        "`python3 -m venv` (making the peers' virtual environment)",
    )?;
    let log = root.join("pip.log");
    let pip = run(
        Command::new(&peers.python)
            .args([
                "-m",
                "pip",
                "install",
                "--no-input",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(&req_path),
        "`pip install -r tests/peers/requirements.txt` (needs the Python package index)",
    );
    let _ = std::fs::write(
        &log,
        match &pip {
            Ok(o) => String::from_utf8_lossy(&o.stdout).into_owned(),
            Err(e) => e.clone(),
        },
    );
    pip?;
    if !peers.rerun.is_file() {
        return Err(format!("{} was not installed", peers.rerun.display()));
    }
    std::fs::write(&stamp, &stamp_text)
        .map_err(|e| format!("cannot write {}: {e}", stamp.display()))?;
    say(&format!(
        "twin-peers: provisioned in {:.0} s (pip's log: {})",
        t0.elapsed().as_secs_f64(),
        log.display()
    ));
    Ok(peers)
}

/// `TWIN_PYTHON`: that interpreter, and the `rerun` next to it (its scripts folder) or on
/// PATH.
fn existing_python(py: PathBuf) -> Result<Peers, String> {
    let out = run(
        Command::new(&py).args([
            "-c",
            "import sysconfig; print(sysconfig.get_path('scripts'))",
        ]),
        &format!("TWIN_PYTHON={}", py.display()),
    )?;
    let scripts = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let rerun = if scripts.join("rerun").is_file() {
        scripts.join("rerun")
    } else {
        PathBuf::from("rerun")
    };
    Ok(Peers { python: py, rerun })
}

/// With `TWIN_PYTHON`, the modules must import.
fn check_modules(peers: &Peers, names: &[&str]) {
    let modules: Vec<&str> = names.iter().filter(|n| **n != "rerun").copied().collect();
    if modules.is_empty() {
        return;
    }
    let import = format!("import {}", modules.join(", "));
    if let Err(e) = run(
        Command::new(&peers.python).args(["-c", &import]),
        &format!("`{import}` in TWIN_PYTHON={}", peers.python.display()),
    ) {
        panic!(
            "test peer missing: {e}\nFix: install the pinned versions of {} into that \
             interpreter, or unset TWIN_PYTHON to let the tests make their own venv, or set \
             {SKIP_VAR}={} to skip",
            requirements().display(),
            modules.join(",")
        );
    }
}

/// The `rerun` CLI must be the version the recordings are written with.
fn check_rerun(peers: &Peers) {
    let v = Command::new(&peers.rerun).arg("--version").output();
    let ok = v.as_ref().is_ok_and(|o| {
        o.status.success() && String::from_utf8_lossy(&o.stdout).contains(RERUN_VERSION)
    });
    assert!(
        ok,
        "the `rerun` CLI {RERUN_VERSION} is needed (tried {}: {:?}). Fix: `pip install \
         rerun-sdk=={RERUN_VERSION}` into the peers' python, or unset TWIN_PYTHON, or set \
         {SKIP_VAR}=rerun to skip",
        peers.rerun.display(),
        v.map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
    );
}
