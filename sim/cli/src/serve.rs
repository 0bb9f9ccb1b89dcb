//! `twin serve-r17`: the virtual R17 on TCP ports or a pseudo-terminal.

use anyhow::Context;
use sim_core::{IdealRig, Scene};
use sim_physics::{Fault, TwinSpec, VirtualOptions, VirtualR17};
use std::io::Write;
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::Arc;

/// Options of [`serve_r17`].
pub struct ServeOptions {
    /// The scene (its robot, stand and radar).
    pub scene: Scene,
    /// `--tcp HOST:PORT`.
    pub tcp: Option<String>,
    /// `--devices HOST:PORT` (with `--pty`).
    pub devices: Option<String>,
    /// `--time-scale K`.
    pub time_scale: f64,
    /// `--fault KIND@SECONDS`.
    pub faults: Vec<Fault>,
    /// `--r17-config FILE`.
    pub r17_config: Option<PathBuf>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--once`.
    pub once: bool,
    /// `--baud` (0: unpaced).
    pub baud: f64,
}

fn bad(msg: String) -> anyhow::Error {
    crate::BadArgs(msg).into()
}

/// Split `HOST:PORT` (as the adapter reads `tcp://HOST:PORT`).
fn host_port(s: &str, flag: &str) -> anyhow::Result<(String, u16)> {
    match sim_hw::PortSpec::parse(&format!("tcp://{s}")) {
        Ok(sim_hw::PortSpec::Tcp { host, port }) => Ok((host, port)),
        Ok(_) => Err(bad(format!("{flag} {s:?}: expected HOST:PORT"))),
        Err(e) => Err(bad(format!("{flag}: {e}"))),
    }
}

/// Bind `count` consecutive ports from `port` on `host` (`port` 0: find a free run).
fn bind_run(host: &str, port: u16, count: u16) -> anyhow::Result<(u16, Vec<TcpListener>)> {
    let attempt = |base: u16| -> std::io::Result<Vec<TcpListener>> {
        (0..count)
            .map(|i| TcpListener::bind((host, base.checked_add(i).unwrap_or(0))))
            .collect()
    };
    if port != 0 {
        let ls = attempt(port).with_context(|| format!("cannot listen on {host}:{port}+"))?;
        return Ok((port, ls));
    }
    for _ in 0..64 {
        let probe = TcpListener::bind((host, 0))?;
        let base = probe.local_addr()?.port();
        drop(probe);
        if base > u16::MAX - count {
            continue;
        }
        if let Ok(ls) = attempt(base) {
            return Ok((base, ls));
        }
    }
    anyhow::bail!("no {count} consecutive free ports on {host}")
}

/// Serve the virtual R17 for a scene until killed (or one session with `--once`).
pub fn serve_r17(o: &ServeOptions) -> anyhow::Result<()> {
    if !(o.baud.is_finite() && (o.baud == 0.0 || o.baud >= 50.0)) {
        return Err(bad(format!(
            "--baud {}: must be 0 (unpaced) or at least 50 bit/s",
            o.baud
        )));
    }
    let scene = &o.scene;
    let (plan, robot) = sim_core::plan_scene_with_robot(scene)?;
    let robot = robot
        .ok_or_else(|| scene.error("robot", "the virtual R17 needs the scene's [robot] section"))?;
    let seed = o.seed.unwrap_or_else(|| scene.seed());
    let config = sim_hw::R17Config::read_or_default(o.r17_config.as_deref())?;
    let spec = TwinSpec::for_scene(&robot.robot, scene)?;
    let radar = IdealRig::for_scene(scene, &plan, seed)?;
    let v = Arc::new(
        VirtualR17::new(
            robot,
            spec,
            radar,
            plan.prf_hz,
            VirtualOptions {
                time_scale: o.time_scale,
                faults: o.faults.clone(),
                config,
                seed,
                baud: (o.baud > 0.0).then_some(o.baud),
            },
        )
        .map_err(bad)?,
    );
    let say = |line: String| -> anyhow::Result<()> {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{line}")?;
        out.flush()?;
        Ok(())
    };
    let faults: Vec<String> = o
        .faults
        .iter()
        .map(|f| format!("{:?}@{} s", f.kind, f.at_s))
        .collect();
    let note = format!(
        "time scale {}, seed {seed}{}",
        o.time_scale,
        match faults.is_empty() {
            true => String::new(),
            false => format!(", faults {}", faults.join(", ")),
        }
    );
    if let Some(tcp) = &o.tcp {
        let (host, port) = host_port(tcp, "--tcp")?;
        let (base, mut ls) = bind_run(&host, port, 3)?;
        let (imu, radar, ctrl) = (ls.remove(2), ls.remove(1), ls.remove(0));
        say(format!(
            "virtual R17 listening tcp://{host}:{base} (radar tcp://{host}:{}, IMU tcp://{host}:{}); {note}",
            base + 1,
            base + 2
        ))?;
        v.serve_tcp(ctrl, radar, imu, o.once.then_some(1))?;
        return Ok(());
    }
    let devices = o
        .devices
        .as_deref()
        .ok_or_else(|| bad("--pty needs --devices HOST:PORT".into()))?;
    let (host, port) = host_port(devices, "--devices")?;
    let (base, mut ls) = bind_run(&host, port, 2)?;
    let (imu, radar) = (ls.remove(1), ls.remove(0));
    v.serve_devices(radar, imu);
    let (mut master, slave) =
        serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
    serialport::SerialPort::set_timeout(&mut master, std::time::Duration::from_secs(3600))?;
    let name = serialport::SerialPort::name(&slave)
        .ok_or_else(|| anyhow::anyhow!("the pseudo-terminal has no name"))?;
    say(format!(
        "virtual R17 on pty {name} (radar tcp://{host}:{base}, IMU tcp://{host}:{}); {note}",
        base + 1
    ))?;
    let reader = master
        .try_clone_native()
        .context("cannot clone the pseudo-terminal")?;
    v.serve_stream(reader, master);
    drop(slave);
    Ok(())
}
