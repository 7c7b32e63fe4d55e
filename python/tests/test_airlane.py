"""airlane's Python module against the C++ command: views, parity, bad input, seeding, the
PettingZoo-style lifecycle, policies and evaluation."""
import csv
import io
import json

import numpy as np
import pytest

import airlane
from conftest import run_cli


def write_json(path, obj):
    path.write_text(json.dumps(obj))
    return path


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------- VecEnv: shapes, views, zero copy

def test_shapes_strides_and_zero_copy():
    env = airlane.VecEnv("case1", num_envs=20, seed=3, threads=1)
    obs, info = env.reset()
    E, S, K = 20, env.max_aircraft, env.obs_dim
    assert obs.shape == (E, S, K) and obs.dtype == np.float32 and K == 30
    P = 48  # 20 instances padded to 16-lane groups, an odd number of them (core/batch.hpp, padded_envs)
    assert obs.strides == (4, 4 * P, 4 * P * S)
    assert info["active"].shape == (E, S) and info["episode_done"].shape == (E,)
    ptr = obs.__array_interface__["data"][0]
    acts = np.ones((E, S), np.int32)
    obs2, reward, term, trunc, info2 = env.step(acts)
    # the same buffer, updated in place: a view, never a copy
    assert obs2.__array_interface__["data"][0] == ptr
    assert np.shares_memory(obs, obs2)
    assert not obs.flags.owndata and obs.base is not None
    assert reward.shape == (E, S) and term.shape == (E, S) and not trunc.any()
    # masks say which slots hold aircraft; inactive slots observe zeros
    assert ((info2["active"] == 0) | (info2["active"] == 1)).all()
    assert np.all(obs2[info2["active"] == 0] == 0)
    # read-only: the views are the simulator's state (a write would outlive the next step)
    for view in (obs2, reward, term, info2["active"], info2["episode_done"]):
        assert not view.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        obs2[0, 0, 0] = 1.0


def test_bitwise_scalar_equals_simd_through_python_over_whole_episodes():
    a = airlane.VecEnv("case2", num_envs=8, seed=5, impl="simd")
    b = airlane.VecEnv("case2", num_envs=8, seed=5, impl="scalar")
    oa, ia = a.reset()
    ob, ib = b.reset()
    rng = np.random.default_rng(0)
    done = np.zeros(8, bool)
    for t in range(700):
        act = rng.integers(0, 3, (8, a.max_aircraft))
        oa, ra, ta, _, ia = a.step(act)
        ob, rb, tb, _, ib = b.step(act)
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(ta, tb)
        done |= ia["episode_done"].astype(bool)
    assert done.all()  # whole episodes, auto-reset included


def test_parity_with_the_cli_over_whole_episodes(tmp_path):
    """hold everywhere: every row of `airlane sim --dump` is reproduced through VecEnv"""
    dump = tmp_path / "hold.csv"
    run_cli("sim", "--scenario", "case2", "--envs", "3", "--episodes", "1", "--policy", "hold", "--seed", "9",
            "--dump", dump)
    want = {(int(r["env"]), float(r["t_s"]), int(r["ac"])): r for r in read_csv(dump)}
    env = airlane.VecEnv("case2", num_envs=3, seed=9)
    obs, info = env.reset()
    got = {}
    first_done = np.zeros(3, bool)
    while not first_done.all():
        obs, reward, term, trunc, info = env.step(np.ones((3, env.max_aircraft), np.int64))
        for e in np.flatnonzero(~first_done):
            for s in np.flatnonzero(info["acted"][e]):
                ac = info["dep_ac_id"][e, s] if term[e, s] else info["ac_id"][e, s]
                got[(e, float(info["t_s"][e]), int(ac))] = float(reward[e, s])
        first_done |= info["episode_done"].astype(bool)
    assert set(got) == set(want)
    for k, r in got.items():
        assert r == pytest.approx(float(want[k]["reward"]), rel=1e-5, abs=1e-7)


def test_finished_metrics_match_the_cli():
    env = airlane.VecEnv("case1", num_envs=4, seed=2024)
    env.reset()
    goals = {}
    while len(goals) < 4:
        _, _, _, _, info = env.step(np.ones((4, env.max_aircraft), np.int32))
        fin = env.finished()
        for e in np.flatnonzero(info["episode_done"]):
            goals.setdefault(int(e), int(fin["goals"][e]))
    out = json.loads(run_cli("sim", "--scenario", "case1", "--envs", "4", "--episodes", "1", "--policy", "hold",
                             "--seed", "2024", "--json"))
    assert np.mean(list(goals.values())) == pytest.approx(out["controllers"]["hold"]["mean_goals"])


def test_flight_costs_in_infos_and_evaluate_match_the_cli():
    # mixed fleet: the departed aircraft's fuel, advisories and delay in the infos add up to the
    # episode's metrics, and evaluate() reports what `airlane sim --json` does
    env = airlane.VecEnv("case1-mixed", num_envs=2, seed=5, threads=1)
    env.reset()
    fuel, adv, fins = [0.0, 0.0], [0.0, 0.0], {}
    while len(fins) < 2:
        _, _, _, _, info = env.step(np.full((2, env.max_aircraft), 2, np.int32))
        dep = info["departed"] == 1
        for e in range(2):
            if e in fins:
                continue
            fuel[e] += float(info["dep_fuel_kg"][e][dep[e]].sum())
            adv[e] += float(info["dep_advisories"][e][dep[e]].sum())
            assert np.all(info["dep_delay_s"][e][dep[e]] < 0)  # at maximum cruise: early
        fin = env.finished()
        for e in np.flatnonzero(info["episode_done"]):
            fins.setdefault(int(e), (float(fin["fuel_kg_sum"][e]), int(fin["advisories"][e])))
    for e in range(2):
        assert fuel[e] == pytest.approx(fins[e][0], rel=1e-5)
        assert adv[e] == fins[e][1] == 30  # one advisory per aircraft: to maximum cruise
    got = airlane.evaluate(lambda obs, mask: np.ones(mask.shape, np.int32), "case1-mixed", episodes=4, seed=3)
    out = json.loads(run_cli("sim", "--scenario", "case1-mixed", "--envs", "4", "--episodes", "1", "--policy", "hold",
                             "--seed", "3", "--json"))
    a, b = got["controllers"]["policy"], out["controllers"]["hold"]
    assert a["mean_fuel_kg"] == pytest.approx(b["mean_fuel_kg"]) and a["mean_fuel_kg"] > 500
    assert a["schedule"] == pytest.approx(b["schedule"])


def test_uncertainty_is_the_clis_world():
    # the same uncertain world from Python and from `airlane sim --uncertainty`: the same episodes
    u = '{"position_sigma_nm": 0.5, "response_s": [6, 18], "uncooperative": 0.1, "wind_max_kt": 60}'
    res = airlane.evaluate(lambda obs, mask: np.ones(mask.shape, np.int32), "case2", episodes=6, seed=3, uncertainty=u)
    out = json.loads(run_cli("sim", "--scenario", "case2", "--envs", "6", "--episodes", "1", "--policy", "hold",
                             "--seed", "3", "--uncertainty", u, "--json"))
    assert res["controllers"]["policy"]["mean_goals"] == out["controllers"]["hold"]["mean_goals"]
    assert res["controllers"]["policy"]["mean_delay_s"] == pytest.approx(out["controllers"]["hold"]["mean_delay_s"])
    exact = json.loads(run_cli("sim", "--scenario", "case2", "--envs", "6", "--episodes", "1", "--policy", "hold",
                               "--seed", "3", "--json"))
    assert exact["controllers"]["hold"]["mean_delay_s"] != out["controllers"]["hold"]["mean_delay_s"]  # the wind
    env = airlane.VecEnv("case2", num_envs=2, seed=1, uncertainty="realistic")
    assert json.loads(env.scenario_json)["uncertainty"]["position_sigma_nm"] == 0.25
    with pytest.raises(ValueError, match="uncertainty.ignore"):
        airlane.VecEnv("case2", num_envs=2, uncertainty='{"ignore": 2}')


# ---------------------------------------------------------------- bad input: clear errors, no crash

@pytest.mark.parametrize("bad, msg", [
    (np.ones((5, 3), np.int32), "expected shape"),
    (np.ones((4,), np.int32), "expected shape"),
    (np.ones((4, 1, 1), np.int32), "expected shape"),
    ("float", "integer dtype"),
    ("three", "values in {0, 1, 2}"),
    ("minus", "values in {0, 1, 2}"),
    ([[1, 1]], "numpy array"),
    (None, "numpy array"),
])
def test_bad_actions_raise_value_error(bad, msg):
    env = airlane.VecEnv("case2", num_envs=4, seed=1)
    env.reset()
    S = env.max_aircraft
    if isinstance(bad, str):
        bad = {"float": np.ones((4, S), np.float32), "three": np.full((4, S), 3, np.int32),
               "minus": np.full((4, S), -1, np.int64)}[bad]
    with pytest.raises(ValueError, match=msg.replace("{", r"\{").replace("}", r"\}")):
        env.step(bad)
    env.step(np.ones((4, S), np.int32))  # still usable


def test_wrong_state_and_bad_construction():
    env = airlane.VecEnv("case2", num_envs=2)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.ones((2, env.max_aircraft), np.int32))
    env.reset()
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.ones((2, env.max_aircraft), np.int32))
    with pytest.raises(ValueError, match="not a built-in scenario"):
        airlane.VecEnv("case7")
    with pytest.raises(ValueError, match="num_envs"):
        airlane.VecEnv("case1", num_envs=0)
    with pytest.raises(OSError, match="No such file"):
        airlane.VecEnv("/nonexistent/sector.json")
    with pytest.raises(ValueError, match="impl"):
        airlane.VecEnv("case1", impl="gpu")


# ---------------------------------------------------------------- seeding

def test_same_seed_same_run_other_seed_other_run():
    def run(seed):
        env = airlane.VecEnv("case1", num_envs=4, seed=seed)
        obs, _ = env.reset()
        out = [np.array(obs)]
        rng = np.random.default_rng(1)
        for _ in range(50):
            obs, *_ = env.step(rng.integers(0, 3, (4, env.max_aircraft)))
            out.append(np.array(obs))
        return np.stack(out)
    assert np.array_equal(run(11), run(11))
    assert not np.array_equal(run(11), run(12))
    # reset(seed=...) restarts from that seed (the first observations are the same for every seed:
    # each route's first aircraft enters at t = 0; the arrival draws show later)
    env = airlane.VecEnv("case1", num_envs=4, seed=11)
    hold = np.ones((4, env.max_aircraft), np.int32)

    def after(seed, steps=40):
        env.reset(seed=seed)
        for _ in range(steps):
            obs, *_ = env.step(hold)
        return np.array(obs)
    a, b, c = after(11), after(12), after(11)
    assert not np.array_equal(a, b) and np.array_equal(a, c)


# ---------------------------------------------------------------- ParallelEnv

def test_parallel_env_api_like_pettingzoo_parallel_api_test():
    env = airlane.ParallelEnv("case1", seed=4)
    obs, infos = env.reset()
    assert set(obs) == set(env.agents) == set(infos)
    assert set(env.agents) <= set(env.possible_agents)
    seen = set(env.agents)
    done_agents = set()
    for step in range(2000):
        for a in env.agents:
            assert env.observation_space(a).contains(obs[a])
            assert env.action_space(a).n == 3
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rew, term, trunc, infos = env.step(actions)
        keys = set(obs)
        assert keys == set(rew) == set(term) == set(trunc) == set(infos)
        assert set(actions) <= keys  # every agent that acted reports
        assert keys <= set(env.possible_agents)
        for a in keys:
            assert {"x_nm", "y_nm", "along_nm", "tas_kt", "cas_kt", "route", "conflicted"} <= set(infos[a])
        for a, t in term.items():
            if t:
                done_agents.add(a)
                assert a not in env.agents  # terminated agents leave
        assert not (done_agents & set(env.agents))  # and never come back
        seen |= set(env.agents)
        if not env.agents:
            break
    assert not env.agents and len(done_agents) == 30 and seen == done_agents
    assert all(a.split("-")[0] in ("R1", "R2", "R3") for a in seen)
    assert env.state().shape[1] == 5
    # the same seed replays the same episode, another seed another one
    def episode(seed):
        e = airlane.ParallelEnv("case1", seed=seed)
        e.reset()
        trace = []
        while e.agents:
            obs, *_ = e.step({a: 1 for a in e.agents})
            trace += [(a, obs[a].tobytes()) for a in sorted(obs)]
        return trace
    assert episode(4) == episode(4)
    assert episode(4) != episode(5)
    with pytest.raises(ValueError, match="not a live agent"):
        e = airlane.ParallelEnv("case1", seed=4)
        e.reset()
        e.step({"R9-99": 1})


def test_parallel_env_episode_k_is_instance_0_episode_k_of_the_cli(tmp_path):
    dump = tmp_path / "hold.csv"
    run_cli("sim", "--scenario", "case2", "--envs", "1", "--episodes", "2", "--policy", "hold", "--seed", "7",
            "--dump", dump)
    rows = read_csv(dump)
    env = airlane.ParallelEnv("case2", seed=7)
    for episode in range(2):
        want = {(float(r["t_s"]), f"{r['route']}-{r['ac']}"): r for r in rows if int(r["episode"]) == episode}
        got = {}
        obs, infos = env.reset()
        t = 0.0
        while env.agents:
            acting = list(env.agents)
            obs, rew, term, trunc, infos = env.step({a: 1 for a in acting})
            t += 12.0
            for a in acting:
                got[(t, a)] = (rew[a], infos[a]["x_nm"], infos[a]["y_nm"], term[a])
        assert set(got) == set(want)
        for k, (r, x, y, _) in got.items():
            assert r == pytest.approx(float(want[k]["reward"]), rel=1e-5, abs=1e-7)
            assert x == pytest.approx(float(want[k]["x_nm"]), abs=1e-3)
            assert y == pytest.approx(float(want[k]["y_nm"]), abs=1e-3)


# ---------------------------------------------------------------- Policy and evaluate

def test_policy_probs_equal_dump_policy(checkpoint, tmp_path):
    dump = tmp_path / "pol.csv"
    run_cli("sim", "--scenario", "case2", "--envs", "2", "--episodes", "1", "--policy", checkpoint,
            "--dump-policy", dump)
    rows = read_csv(dump)[:500]
    pol = airlane.Policy(checkpoint)
    x = np.array([[float(r[f"in_{k}"]) for k in range(pol.obs_dim)] for r in rows], np.float32)
    p, v = pol.probs(x)
    want_p = np.array([[float(r[f"p_{k}"]) for k in range(3)] for r in rows])
    want_v = np.array([float(r["value"]) for r in rows])
    # the dump prints 7 significant digits of the inputs and 6 of the outputs
    np.testing.assert_allclose(p, want_p, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(v, want_v, rtol=1e-4, atol=1e-5)
    a = pol.act(x)
    assert a.shape == (len(rows),) and set(np.unique(a)) <= {0, 1, 2}
    with pytest.raises(ValueError, match="obs"):
        pol.probs(np.zeros((3, 7), np.float32))


def test_evaluate_equals_airlane_eval_json(checkpoint):
    pol = airlane.Policy(checkpoint)
    got = airlane.evaluate(pol, "case2", episodes=24, seed=2024)["controllers"]["learned (greedy)"]
    cli = json.loads(run_cli("eval", "--policy", checkpoint, "--scenario", "case2", "--episodes", "24", "--seed",
                             "2024", "--json", "--no-baselines"))["controllers"]["learned (greedy)"]
    for k in ("mean_goals", "median_goals", "mean_delay_s", "los_pairs", "conflicted", "resolution_rate"):
        assert got[k] == pytest.approx(cli[k], rel=1e-12), k
    # a Python callable flying the same greedy policy gives the same episodes
    call = airlane.evaluate(lambda obs, mask: pol.act(obs, mask), "case2", episodes=24, seed=2024)
    assert call["controllers"]["policy"]["mean_goals"] == pytest.approx(got["mean_goals"])
    assert call["controllers"]["policy"]["mean_delay_s"] == pytest.approx(got["mean_delay_s"], rel=1e-6)
    with pytest.raises(ValueError, match="actions must be in"):
        airlane.evaluate(lambda obs, mask: np.full(mask.shape, 7), "case2", episodes=2)
    with pytest.raises(ValueError, match="expected an airlane.Policy or a callable"):
        airlane.evaluate(42, "case2")


@pytest.mark.parametrize("shield", ["rule", "cpa"])
def test_shield_in_evaluate_is_the_clis_and_vecenv_marks_what_it_replaced(checkpoint, shield):
    pol = airlane.Policy(checkpoint)
    got = airlane.evaluate(pol, "case2", episodes=16, seed=2024, shield=shield)["controllers"]
    cli = json.loads(run_cli("eval", "--policy", checkpoint, "--scenario", "case2", "--episodes", "16", "--seed",
                             "2024", "--json", "--no-baselines", "--shield", shield))["controllers"]
    sh = got["learned + shield " + shield]
    assert sh["shield_intervention_rate"] == pytest.approx(cli["learned + shield " + shield]["shield_intervention_rate"])
    assert sh["mean_goals"] == pytest.approx(cli["learned + shield " + shield]["mean_goals"])
    assert 0 <= sh["shield_intervention_rate"] < 1
    # a callable behind the shield: the same flight as the Policy behind it
    call = airlane.evaluate(lambda obs, mask: pol.act(obs, mask), "case2", episodes=16, seed=2024, shield=shield)
    assert call["controllers"]["policy + shield " + shield]["shield_intervention_rate"] == pytest.approx(
        sh["shield_intervention_rate"])
    with pytest.raises(ValueError, match='shield: unknown shield "tcas" \\(expected rule or cpa\\)'):
        airlane.evaluate(pol, "case2", episodes=2, shield="tcas")
    # VecEnv: everyone told to speed up on the dense sector; the shield slows those that must yield
    env = airlane.VecEnv("case1-dense", num_envs=8, seed=3, shield=shield)
    plain = airlane.VecEnv("case1-dense", num_envs=8, seed=3)
    assert env.shield == shield and plain.shield == ""
    obs, info = env.reset()
    plain.reset()
    replaced = 0
    los = {"shield": 0.0, "plain": 0.0}
    for _ in range(300):
        fast = np.full((8, env.max_aircraft), 2, np.int32)
        obs, rew, term, trunc, info = env.step(fast)
        los["shield"] += float(info["los"].sum())
        los["plain"] += float(plain.step(fast)[4]["los"].sum())
        assert info["shielded"].shape == (8, env.max_aircraft)
        replaced += int(info["shielded"].sum())
    assert replaced == env.interventions > 0
    assert env.decisions > env.interventions
    assert "shielded" not in plain.step(fast)[4] and plain.interventions == 0
    assert los["shield"] < los["plain"]
    with pytest.raises(ValueError, match='shield: unknown shield "tcas"'):
        airlane.VecEnv("case1", shield="tcas")


def test_bench_reports_both_rates():
    r = airlane.bench("case1", num_envs=64, steps=10)
    assert r["native_agent_steps_per_s"] > 0 and r["python_agent_steps_per_s"] > 0


def replay_data(html):
    """The JSON object the replay page carries (`const D = {...};`)."""
    return json.JSONDecoder().raw_decode(html, html.index("const D = ") + len("const D = "))[0]


def test_parallel_env_render_is_the_html_replay_of_the_cli(tmp_path):
    page = tmp_path / "hold.html"
    run_cli("render", "--scenario", "case2", "--baseline", "hold", "--seed", "5", "-o", page)
    want = replay_data(page.read_text())
    env = airlane.ParallelEnv("case2", seed=5)
    env.reset()
    steps = 0
    while env.agents:
        env.step({a: 1 for a in env.agents})
        steps += 1
        if steps == 10:  # the episode so far: the first 11 frames
            part = replay_data(env.render())
            assert part["frames"] == want["frames"][:11]
    got = replay_data(env.render())
    assert got["frames"] == want["frames"] and got["routes"] == want["routes"]
    assert env.render().lstrip().lower().startswith("<!doctype html")
    # the next episode records afresh
    env.reset()
    env.step({a: 1 for a in env.agents})
    assert len(replay_data(env.render())["frames"]) == 2
    env.render_mode = "ansi"
    assert "kt CAS" in env.render()


def test_policy_from_safetensors_equals_the_checkpoint(checkpoint, tmp_path):
    st = tmp_path / "p.safetensors"
    run_cli("export", checkpoint, "-o", st)
    a, b = airlane.Policy(checkpoint), airlane.Policy(str(st))
    x = np.random.default_rng(0).normal(size=(257, a.obs_dim)).astype(np.float32)
    pa, va = a.probs(x)
    pb, vb = b.probs(x)
    assert np.array_equal(pa, pb) and np.array_equal(va, vb)
    # and the CLI flies it: the same evaluation as the checkpoint
    ra = airlane.evaluate(a, "case2", episodes=8, seed=2024)["controllers"]["learned (greedy)"]
    rb = airlane.evaluate(b, "case2", episodes=8, seed=2024)["controllers"]["learned (greedy)"]
    assert ra == rb
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(st.read_bytes()[:100])
    with pytest.raises(ValueError, match="bad.safetensors"):
        airlane.Policy(str(bad))


@pytest.mark.parametrize("encoder", ["paper", "attention"])
def test_pytorch_module_of_the_export_reproduces_airlane(encoder, checkpoint, tmp_path):
    torch = pytest.importorskip("torch")
    from airlane.torch_policy import load_module

    ckpt = checkpoint
    if encoder == "attention":  # 5 neighbours, 3 heads of 4: shapes the defaults would not catch
        run_cli("train", "--scenario", "case2", "--envs", "16", "--iterations", "2", "--threads", "2", "--encoder",
                "attention", "--neighbours", "5", "--config", write_json(tmp_path / "c.json", {"heads": 3, "head_dim": 4}),
                "--out", tmp_path / "run")
        ckpt = str(tmp_path / "run" / "ckpt_last.bin")
    st = tmp_path / "p.safetensors"
    run_cli("export", ckpt, "-o", st)
    pol = airlane.Policy(ckpt)
    net = load_module(str(st))
    x = np.random.default_rng(1).normal(size=(300, pol.obs_dim)).astype(np.float32)
    x[:5, 6:] = 0  # no neighbour
    if encoder == "attention":
        x[5:40, 6 + 8 * 3:] = 0  # the last two missing
    p, v = pol.probs(x)
    with torch.no_grad():
        tp, tv = net(torch.from_numpy(x))
    np.testing.assert_allclose(tp.numpy(), p, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(tv.numpy().reshape(-1), np.asarray(v).reshape(-1), rtol=1e-4, atol=1e-5)
