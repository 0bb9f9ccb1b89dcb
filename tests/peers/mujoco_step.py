# MuJoCo stepping robots/r17/r17.urdf as `twin bench arm` steps the twin's arm: a position
# actuator per joint (kp 2000, kv 20), implicitfast, contacts off, 1 kHz. Not a test: the
# side-by-side speed figure of BENCHMARKS.md. Run with `pip install mujoco` and
#   python tests/peers/mujoco_step.py robots/r17/r17.urdf
import time, sys, re, mujoco, numpy as np
urdf = sys.argv[1]
m0 = mujoco.MjModel.from_xml_path(urdf)
import tempfile, os
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, 'r17.xml')
    mujoco.mj_saveLastXML(path, m0)
    xml = open(path).read()
joints = [m0.joint(i).name for i in range(m0.njnt)]
act = ''.join(f'<position joint="{j}" kp="2000" kv="20"/>' for j in joints)
xml = xml.replace('</mujoco>', f'<actuator>{act}</actuator></mujoco>')
xml = re.sub(r'<option[^>]*/>', '', xml)
xml = xml.replace('<worldbody>', '<option timestep="0.001" integrator="implicitfast"><flag contact="disable"/></option><worldbody>', 1)
m = mujoco.MjModel.from_xml_string(xml)
d = mujoco.MjData(m)
q0 = np.array([0.0, 0.3, 0.6, 0.0, 0.4, 0.0])[: m.nq]
d.qpos[:] = q0; d.ctrl[:] = q0
for _ in range(1000): mujoco.mj_step(m, d)
best = []
for rep in range(5):
    n = 200000
    t = time.perf_counter()
    for k in range(n):
        d.ctrl[0] = 0.3 * np.sin(k * 1e-3)
        mujoco.mj_step(m, d)
    best.append((time.perf_counter() - t) / n * 1e6)
print(f"mujoco {mujoco.__version__}: nq {m.nq}, nu {m.nu}, {sorted(best)} us/step (Python loop incl.)")
# Without the Python loop: mj_step's own loop over nstep steps.
t = time.perf_counter(); mujoco.mj_step(m, d, nstep=200000); dt = (time.perf_counter() - t) / 200000 * 1e6
print(f"mj_step(nstep=200000): {dt:.2f} us/step")
