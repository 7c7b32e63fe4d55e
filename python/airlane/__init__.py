"""airlane from Python: the vectorized batch sector simulator, a PettingZoo-style one-sector env,
trained policies, and evaluation, all running airlane's C++ code.

    env = airlane.VecEnv("case1", num_envs=4096, seed=1, threads=2)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(actions)

Layout. Arrays returned by ``reset``/``step`` are numpy *views* of the simulator's own buffers (no
copy per step). Slot arrays have shape (num_envs, max_aircraft) and observations (num_envs,
max_aircraft, obs_dim); they are strided, not C-contiguous: element [e, s, k] lives at byte
4 * (k * S * P + s * P + e), P = num_envs rounded up to 16, S = max_aircraft. They stay valid until
the next ``step`` or ``reset`` of the same env, which overwrites them; copy what you keep. They
are read-only (a write would change the simulation: a step leaves an empty slot's zeros as they are).

Semantics (the C++ ones, see core/batch.hpp). Every slot belongs to one route for life. After a
step, per slot: ``info["acted"]`` = the aircraft present when the step began flew the action given,
``reward`` is its reward; ``terminated`` (= ``info["departed"]``) = it left during the step (exit or
removal), so ``obs`` holds no next observation for it; ``info["fresh"]`` = a new aircraft entered
the slot, ``obs`` is its first observation; otherwise ``info["active"]`` means ``obs`` is the next
observation of the aircraft that acted. Actions of inactive slots are ignored. ``truncated`` is
always 0: an episode ends when all its aircraft have spawned and left. On the step an episode ends,
``info["episode_done"][e] = 1``, ``env.finished()`` holds its metrics, and the instance has already
reset in place: its first aircraft are ``fresh`` (auto-reset). Masks are float32 0/1.
"""
import os

# OpenMP threads that sleep at barriers instead of spinning, as the airlane command runs them
# (core/threads.hpp); libgomp reads this when the extension loads it, so it is set first
if "GOMP_SPINCOUNT" not in os.environ:
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numpy as np

from . import _airlane
from ._airlane import builtin_scenarios, native_steps_per_s

__all__ = ["VecEnv", "ParallelEnv", "Policy", "evaluate", "bench", "builtin_scenarios", "spaces"]

# gymnasium's spaces when importable, otherwise minimal ones with the same attributes
try:  # pragma: no cover - gymnasium is not installable here (no PyPI)
    from gymnasium import spaces  # type: ignore
except ImportError:
    class _Box:
        def __init__(self, low, high, shape, dtype=np.float32, seed=None):
            self.shape, self.dtype = tuple(shape), np.dtype(dtype)
            self.low = np.full(self.shape, low, dtype=self.dtype)
            self.high = np.full(self.shape, high, dtype=self.dtype)
            self._rng = np.random.default_rng(seed)

        def sample(self):
            lo = np.where(np.isfinite(self.low), self.low, -1.0)
            hi = np.where(np.isfinite(self.high), self.high, 1.0)
            return self._rng.uniform(lo, hi).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return x.shape == self.shape and np.can_cast(x.dtype, self.dtype) and bool(
                np.all(x >= self.low) and np.all(x <= self.high))

        def __repr__(self):
            return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    class _Discrete:
        def __init__(self, n, seed=None):
            self.n, self.shape, self.dtype = int(n), (), np.dtype(np.int64)
            self._rng = np.random.default_rng(seed)

        def sample(self):
            return np.int64(self._rng.integers(self.n))

        def contains(self, x):
            try:
                return float(x).is_integer() and 0 <= int(x) < self.n
            except (TypeError, ValueError):
                return False

        def __repr__(self):
            return f"Discrete({self.n})"

    class spaces:  # noqa: N801 - the module-like namespace gymnasium users expect
        Box = _Box
        Discrete = _Discrete


class VecEnv(_airlane.VecEnv):
    """The batch of sector instances. ``VecEnv(scenario, num_envs, seed, threads, impl="simd",
    uncertainty="", shield="")``: scenario is a built-in name ("case1", "case2", "case1-dense", "case3",
    "case1-rotated") or a scenario JSON file; uncertainty a named level ("exact", "realistic") or a
    JSON object patched over the scenario's uncertainty block (docs/model.md). ``shield="rule"``
    passes every step's actions through the rule's shield (docs/model.md, "Shield") before they are
    flown: ``info["shielded"]`` (E, S) marks the actions it replaced, ``interventions`` and
    ``decisions`` count them. (The shield needs the sector's state, so it lives here and in
    ``evaluate``, not in ``Policy.act``, which sees observations only.) See the module docstring for
    layout and semantics."""

    @property
    def single_action_space(self):
        return spaces.Discrete(3)

    @property
    def single_observation_space(self):
        return spaces.Box(-np.inf, np.inf, (self.obs_dim,), np.float32)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Policy(_airlane.Policy):
    """A trained policy: ``Policy("runs/x/ckpt_best.bin", precision="fp32"|"bf16"|"eigen")``.
    ``probs(obs)`` -> (probabilities (B, 3) of slow/hold/fast, values (B,)) for obs (B, obs_dim);
    ``act(obs, mask=None, greedy=True)`` takes obs (..., obs_dim) and returns int32 actions (...),
    1 (hold) where ``mask`` is 0."""

    def act(self, obs, mask=None, greedy=True, rng=None):
        obs = np.asarray(obs, dtype=np.float32)
        if obs.shape[-1] != self.obs_dim:
            raise ValueError(f"obs: expected last dimension {self.obs_dim}, got shape {obs.shape}")
        lead = obs.shape[:-1]
        flat = obs.reshape(-1, self.obs_dim)
        sel = np.ones(flat.shape[0], bool) if mask is None else (np.asarray(mask).reshape(-1) != 0)
        if sel.shape[0] != flat.shape[0]:
            raise ValueError(f"mask: expected shape {lead}, got {np.asarray(mask).shape}")
        out = np.ones(flat.shape[0], np.int32)
        if sel.any():
            p, _ = self.probs(np.ascontiguousarray(flat[sel]))
            if greedy:
                out[sel] = np.argmax(p, axis=1)
            else:
                rng = rng or np.random.default_rng()
                u = rng.random(p.shape[0])[:, None]
                out[sel] = np.minimum((u > np.cumsum(p, axis=1)).sum(axis=1), 2)
        return out.reshape(lead)


def evaluate(policy, scenario, episodes=200, seed=2024, threads=0, baselines=False, uncertainty="", shield=""):
    """Greedy episodes (one per instance, seed ``seed``) of an ``airlane.Policy`` or of a callable
    ``f(obs (E, S, K), mask (E, S)) -> actions (E, S)``; returns the dict ``airlane eval --json``
    prints (controllers "learned (greedy)" for a Policy, "policy" for a callable, plus "rule" and
    "hold" with ``baselines=True``), in the world ``uncertainty`` names (as ``VecEnv``).
    ``shield="rule"`` flies the controller behind the rule's shield (``airlane eval --shield rule``):
    its entry is then "learned + shield rule" ("policy + shield rule") with
    ``shield_intervention_rate``, the actions it replaced per aircraft-decision."""
    return _airlane.evaluate(policy, scenario, episodes, seed, threads, baselines, uncertainty, shield)


def bench(scenario="case1", num_envs=4096, steps=200, threads=0, seed=1):
    """Agent-steps/s of the native vectorized step and of VecEnv.step through Python with random
    numpy actions (a pool of 16 pre-drawn arrays), measured in the same run."""
    import time
    native = native_steps_per_s(scenario, num_envs, steps, threads, seed)
    env = VecEnv(scenario, num_envs=num_envs, seed=seed, threads=threads)
    obs, info = env.reset()
    rng = np.random.default_rng(seed)
    pool = [rng.integers(0, 3, (num_envs, env.max_aircraft), dtype=np.int32) for _ in range(16)]
    agent_steps = 0.0
    t0 = time.perf_counter()
    for t in range(steps):
        agent_steps += float(info["active"].sum())
        obs, reward, term, trunc, info = env.step(pool[t % 16])
    python = agent_steps / (time.perf_counter() - t0)
    return {"native_agent_steps_per_s": native, "python_agent_steps_per_s": python, "ratio": python / native,
            "num_envs": num_envs, "steps": steps}


class ParallelEnv:
    """One sector, PettingZoo's parallel API. Agents are the aircraft in the sector, named
    "<route>-<id>" (id unique within the episode, in spawn order, e.g. "R1-7"). An aircraft that
    exits (or is removed) is terminated in that step and leaves ``agents`` after it; a new aircraft
    appears in ``agents`` with its first observation (reward 0 in the step it appears). Episode k of
    ``ParallelEnv(scenario, seed=S)`` is exactly instance 0, episode k of ``airlane sim --seed S``.
    A departing agent's final observation is zeros (it has none)."""

    metadata = {"name": "airlane_sector_v0", "render_modes": ["html", "ansi"]}

    def __init__(self, scenario="case1", seed=0, impl="simd"):
        self._scenario, self._seed = scenario, seed
        self._env = VecEnv(scenario, num_envs=1, seed=seed, threads=1, impl=impl)
        self._env.record_replay()  # for render()
        self._routes = self._env.route_names
        self._slot_route = self._env.slot_route
        import json
        self._spec = json.loads(self._env.scenario_json)
        n = self._spec["aircraft_per_episode"]
        self.possible_agents = [f"{r}-{i}" for i in range(n) for r in self._routes]
        self.agents = []
        self._slot_of = {}
        self._obs = None
        self._info = None
        self._need_init = True
        self._k = self._env.obs_dim
        self._obs_space = spaces.Box(-np.inf, np.inf, (self._k,), np.float32)
        self._act_space = spaces.Discrete(3)
        self.render_mode = None
        self._t = 0.0

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def _name(self, slot, ac_id):
        return f"{self._routes[self._slot_route[slot]]}-{int(ac_id)}"

    def _agent_info(self, slot, air, departed=False):
        p = "dep_" if departed else ""  # a departed aircraft: its state when it left
        return {"x_nm": float(air[p + "x_nm"][slot]), "y_nm": float(air[p + "y_nm"][slot]),
                "along_nm": float(air[p + "along_nm"][slot]), "tas_kt": float(air[p + "tas_kt"][slot]),
                "cas_kt": float(air[p + "cas_kt"][slot]), "route": self._routes[self._slot_route[slot]],
                "conflicted": bool(air[p + "conflicted"][slot])}

    def _observe_all(self, obs, info):
        active = info["active"][0]
        ids = info["ac_id"][0]
        self._slot_of = {self._name(s, ids[s]): s for s in np.flatnonzero(active)}
        self.agents = sorted(self._slot_of, key=self._slot_of.get)
        air = self._env.aircraft(0)
        observations = {a: np.array(obs[0, s]) for a, s in self._slot_of.items()}
        infos = {a: self._agent_info(s, air) for a, s in self._slot_of.items()}
        return observations, infos

    def reset(self, seed=None, options=None):
        """Starts the next episode (the first after construction or a new ``seed``). After an
        episode ended the instance has already reset itself: this hands out its first observations."""
        if seed is not None:
            self._seed, self._need_init = seed, True
        if self._need_init or self.agents:
            # first call, new seed, or an episode cut short: start again from the seed's episode 0
            obs, info = self._env.reset(seed=self._seed)
            self._need_init = False
        else:
            obs, info = self._last  # the instance reset itself when the last episode ended
            self._env.record_replay()
        self._last = (obs, info)
        return self._observe_all(obs, info)

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("ParallelEnv.step with no live agents: call reset()")
        a = np.ones((1, self._env.max_aircraft), np.int32)
        for agent, act in actions.items():
            if agent not in self._slot_of:
                raise ValueError(f"actions: {agent!r} is not a live agent")
            if not self._act_space.contains(act):
                raise ValueError(f"actions[{agent!r}]: expected 0, 1 or 2, got {act!r}")
            a[0, self._slot_of[agent]] = int(act)
        acting = dict(self._slot_of)
        obs, reward, term, trunc, info = self._env.step(a)
        self._last = (obs, info)
        done = bool(info["episode_done"][0])
        air = self._env.aircraft(0)
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for agent, s in acting.items():
            left = bool(term[0, s])
            rewards[agent] = float(reward[0, s])
            terminations[agent] = left
            truncations[agent] = False
            observations[agent] = np.zeros(self._k, np.float32) if left else np.array(obs[0, s])
            infos[agent] = self._agent_info(s, air, departed=left)
        if done:
            # the instance has reset in place: its new aircraft belong to the next reset()
            self.agents, self._slot_of = [], {}
            return observations, rewards, terminations, truncations, infos
        active, ids = info["active"][0], info["ac_id"][0]
        live = {self._name(s, ids[s]): s for s in np.flatnonzero(active)}
        for agent, s in live.items():
            if agent not in acting:  # a new aircraft: its first observation
                observations[agent] = np.array(obs[0, s])
                rewards[agent], terminations[agent], truncations[agent] = 0.0, False, False
                infos[agent] = self._agent_info(s, air)
        self._slot_of = live
        self.agents = sorted(live, key=live.get)
        return observations, rewards, terminations, truncations, infos

    def state(self):
        """The whole sector: per slot (x_nm, y_nm, along_nm, tas_kt, active), shape (max_aircraft, 5)."""
        air = self._env.aircraft(0)
        return np.stack([air["x_nm"], air["y_nm"], air["along_nm"], air["tas_kt"], air["active"]], axis=1)

    def render(self):
        """render_mode "html" (or None): the self-contained HTML radar replay of the episode so far
        (the page ``airlane render`` writes), as a string. "ansi": one line per live aircraft now."""
        if self.render_mode != "ansi":
            return self._env.replay_html("ParallelEnv")
        air = self._env.aircraft(0)
        lines = [f"{a}: ({air['x_nm'][s]:.1f}, {air['y_nm'][s]:.1f}) nm, {air['cas_kt'][s]:.0f} kt CAS"
                 + (" conflicted" if air["conflicted"][s] else "") for a, s in self._slot_of.items()]
        return "\n".join(lines)

    def close(self):
        self._env.close()
