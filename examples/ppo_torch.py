#!/usr/bin/env python3
"""PPO in PyTorch through airlane's Python binding, CleanRL style, in one file.

Trains the paper's network (encoder FC 32 on the 3 nearest neighbours' features, two ReLU layers of
256, a 3-way policy head and a value head) as one policy shared by every aircraft of every sector
instance in an ``airlane.VecEnv``: each slot of each instance is a stream of transitions; a slot
whose aircraft left (``terminated``) ends its chain, a slot without an aircraft (``acted`` = 0)
gives no sample. The best policy is picked on held-out seeds (never the report seed 2024), then
``airlane.evaluate`` flies it greedily over 200 episodes of seed 2024.

    VENV/bin/python examples/ppo_torch.py --scenario case2 --minutes 15      (tools/python-env.sh VENV)
    VENV/bin/python examples/ppo_torch.py --smoke                            (a few iterations, checks)

The last line printed is one JSON object: mean_goals, median_goals, mean_delay_s, samples_per_s,
minutes (and the rule/hold baselines and airlane's own trainer rate when --airlane BIN is given).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch
import torch.nn as nn

import airlane


class DDMARL(nn.Module):
    """The paper's network, the tensor names and layout of airlane's safetensors export."""

    def __init__(self, own=6, nb=24, enc=32, hidden=256):
        super().__init__()
        self.own = own
        self.encoder = nn.Linear(nb, enc)
        self.fc1 = nn.Linear(own + enc, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.policy = nn.Linear(hidden, 3)
        self.value = nn.Linear(hidden, 1)
        for m in (self.encoder, self.fc1, self.fc2, self.value):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)
        nn.init.xavier_uniform_(self.policy.weight, gain=0.01)  # near-uniform actions at the start
        nn.init.zeros_(self.policy.bias)

    def forward(self, x):
        e = torch.relu(self.encoder(x[:, self.own:]))
        h = torch.relu(self.fc2(torch.relu(self.fc1(torch.cat([x[:, :self.own], e], 1)))))
        return self.policy(h), self.value(h).squeeze(-1)


def greedy_controller(net):
    """obs (E, S, K), mask (E, S) -> actions (E, S): arg-max, hold where no aircraft."""

    def act(obs, mask):
        e, s, k = obs.shape
        out = np.ones((e, s), np.int32)
        sel = mask.reshape(-1) != 0
        if sel.any():
            x = torch.from_numpy(np.ascontiguousarray(obs.reshape(-1, k)[sel]))
            with torch.no_grad():
                logits, _ = net(x)
            out.reshape(-1)[sel] = logits.argmax(1).numpy()
        return out

    return act


def summary(report, key):
    return report["controllers"][key]


def airlane_trainer_rate(binary, scenario, threads):
    """airlane's own trainer on this machine: agent-steps/s of a short default-preset run."""
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([os.path.abspath(binary), "bench", "--scenario", scenario, "--envs", "64", "--steps", "10", "--reps", "1",
                              "--threads", str(threads), "--train-iterations", "20", "--json"],
                             capture_output=True, text=True, check=True, cwd=d).stdout
    return json.loads(out)["train_agent_steps_per_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="case2")
    ap.add_argument("--minutes", type=float, default=15.0, help="training wall-clock budget")
    ap.add_argument("--iterations", type=int, default=0, help="stop after this many (0: the time budget)")
    ap.add_argument("--envs", type=int, default=128)
    ap.add_argument("--horizon", type=int, default=64)
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--minibatch", type=int, default=4096)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--lr-final", type=float, default=3e-4)
    ap.add_argument("--anneal", type=int, default=0,
                    help="iterations over which lr and entropy anneal (0: over the --minutes budget, or --iterations)")
    ap.add_argument("--ema", type=float, default=0.99,
                    help="the selected and evaluated policy is this moving average of the weights (0: the weights)")
    ap.add_argument("--ent", type=float, default=0.01)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--lam", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--vf", type=float, default=0.5)
    ap.add_argument("--max-grad-norm", type=float, default=0.5)
    ap.add_argument("--select-every", type=int, default=20, help="iterations between held-out selections")
    ap.add_argument("--select-episodes", type=int, default=128)
    ap.add_argument("--episodes", type=int, default=200, help="final greedy episodes, seed 2024")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--airlane", default="", help="the airlane binary: also print its trainer's samples/s")
    ap.add_argument("--smoke", action="store_true", help="3 small iterations; assert the loss is finite and moves")
    args = ap.parse_args()
    if args.smoke:
        args.envs, args.horizon, args.iterations, args.episodes, args.select_every = 16, 32, 3, 8, 2
        args.select_episodes = 8

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    env = airlane.VecEnv(args.scenario, num_envs=args.envs, seed=args.seed, threads=args.threads)
    E, S, K = args.envs, env.max_aircraft, env.obs_dim
    net = DDMARL(nb=K - 6)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, eps=1e-5)
    avg = DDMARL(nb=K - 6)  # the moving average of the weights (as airlane's param_ema)
    avg.load_state_dict(net.state_dict())

    T = args.horizon
    obs_buf = np.zeros((T, E, S, K), np.float32)
    act_buf = np.zeros((T, E, S), np.int64)
    logp_buf = np.zeros((T, E, S), np.float32)
    val_buf = np.zeros((T, E, S), np.float32)
    rew_buf = np.zeros((T, E, S), np.float32)
    valid_buf = np.zeros((T, E, S), bool)  # an aircraft acted: a sample
    done_buf = np.zeros((T, E, S), bool)   # it left during the step: its chain ends

    obs, info = env.reset()
    start = time.perf_counter()
    samples, it = 0, 0
    best, best_state = -1.0, None
    first_loss, last_loss, first_params = None, None, [p.detach().clone() for p in net.parameters()]
    while True:
        if args.iterations and it >= args.iterations:
            break
        if not args.iterations and time.perf_counter() - start >= args.minutes * 60:
            break
        if args.anneal:
            frac = min(1.0, it / args.anneal)
        elif args.iterations:
            frac = it / args.iterations
        else:
            frac = min(1.0, (time.perf_counter() - start) / (args.minutes * 60))
        for g in opt.param_groups:
            g["lr"] = args.lr + frac * (args.lr_final - args.lr)
        ent_coef = args.ent * (1 - frac)

        # rollout: the views are copied into the buffers before the next step overwrites them
        for t in range(T):
            mask = info["active"] != 0
            obs_buf[t] = obs
            valid_buf[t] = mask
            actions = np.ones((E, S), np.int32)
            flat = mask.reshape(-1)
            if flat.any():
                x = torch.from_numpy(obs_buf[t].reshape(-1, K)[flat])
                with torch.no_grad():
                    logits, v = net(x)
                dist = torch.distributions.Categorical(logits=logits)
                a = dist.sample()
                actions.reshape(-1)[flat] = a.numpy()
                act_buf[t].reshape(-1)[flat] = a.numpy()
                logp_buf[t].reshape(-1)[flat] = dist.log_prob(a).numpy()
                val_buf[t].reshape(-1)[flat] = v.numpy()
            obs, reward, terminated, truncated, info = env.step(actions)
            rew_buf[t] = reward
            done_buf[t] = terminated != 0
        # bootstrap: the value of the observation after the last step, where the same aircraft goes on
        next_val = np.zeros((E, S), np.float32)
        live = (info["active"] != 0) & (info["fresh"] == 0)
        if live.any():
            with torch.no_grad():
                _, v = net(torch.from_numpy(np.ascontiguousarray(obs.reshape(-1, K)[live.reshape(-1)])))
            next_val.reshape(-1)[live.reshape(-1)] = v.numpy()

        # GAE per slot: a chain continues while its aircraft acts and has not left
        adv = np.zeros((T, E, S), np.float32)
        last = np.zeros((E, S), np.float32)
        nv = next_val
        for t in reversed(range(T)):
            cont = ~done_buf[t]
            delta = rew_buf[t] + args.gamma * nv * cont - val_buf[t]
            last = np.where(valid_buf[t], delta + args.gamma * args.lam * cont * last, 0.0)
            adv[t] = last
            nv = np.where(valid_buf[t], val_buf[t], 0.0)
        ret = adv + val_buf

        sel = valid_buf.reshape(-1)
        b_obs = torch.from_numpy(obs_buf.reshape(-1, K)[sel])
        b_act = torch.from_numpy(act_buf.reshape(-1)[sel])
        b_logp = torch.from_numpy(logp_buf.reshape(-1)[sel])
        b_adv = torch.from_numpy(adv.reshape(-1)[sel])
        b_ret = torch.from_numpy(ret.reshape(-1)[sel])
        n = b_obs.shape[0]
        samples += n

        # the update: epochs of shuffled minibatches, clipped surrogate, value loss, entropy bonus
        for _ in range(args.epochs):
            perm = torch.from_numpy(rng.permutation(n))
            for lo in range(0, n, args.minibatch):
                idx = perm[lo:lo + args.minibatch]
                logits, v = net(b_obs[idx])
                dist = torch.distributions.Categorical(logits=logits)
                logp = dist.log_prob(b_act[idx])
                mb_adv = b_adv[idx]
                mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                ratio = torch.exp(logp - b_logp[idx])
                pg = torch.max(-mb_adv * ratio, -mb_adv * torch.clamp(ratio, 1 - args.clip, 1 + args.clip)).mean()
                vloss = 0.5 * ((v - b_ret[idx]) ** 2).mean()
                loss = pg + args.vf * vloss - ent_coef * dist.entropy().mean()
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(net.parameters(), args.max_grad_norm)
                opt.step()
                last_loss = float(loss)
                if first_loss is None:
                    first_loss = last_loss
                if not np.isfinite(last_loss):
                    sys.exit(f"error: iteration {it}: the loss is {last_loss}")
        it += 1
        with torch.no_grad():  # warmed up: early averages do not drag the first weights along
            d = min(args.ema, (1 + it) / (10 + it))
            for pa, pn in zip(avg.parameters(), net.parameters()):
                pa.mul_(d).add_(pn, alpha=1 - d)

        if it % args.select_every == 0:
            # selection on held-out seeds (1000 + iteration), never the report seed
            r = airlane.evaluate(greedy_controller(avg), args.scenario, episodes=args.select_episodes,
                                 seed=1000 + it, threads=args.threads)
            g = summary(r, "policy")["mean_goals"]
            if g > best:
                best, best_state = g, {k: v.clone() for k, v in avg.state_dict().items()}
            el = time.perf_counter() - start
            print(f"it {it:4d}  {el / 60:5.1f} min  {samples / el:9.0f} samples/s  loss {last_loss:8.4f}  "
                  f"held-out goals {g:.3f} (best {best:.3f})", flush=True)

    minutes = (time.perf_counter() - start) / 60
    if args.smoke:
        moved = sum(float((p.detach() - q).abs().sum()) for p, q in zip(net.parameters(), first_params))
        assert np.isfinite(first_loss) and np.isfinite(last_loss), "the loss is not finite"
        assert moved > 0 and last_loss != first_loss, "the parameters or the loss did not move"
    if best_state is not None:
        avg.load_state_dict(best_state)
    report = airlane.evaluate(greedy_controller(avg), args.scenario, episodes=args.episodes, seed=2024,
                              threads=args.threads, baselines=True)
    mine = summary(report, "policy")
    out = {"scenario": args.scenario, "mean_goals": mine["mean_goals"], "median_goals": mine["median_goals"],
           "mean_delay_s": mine["mean_delay_s"], "samples_per_s": samples / (minutes * 60), "minutes": minutes,
           "iterations": it, "episodes": args.episodes,
           "rule": {k: summary(report, "rule")[k] for k in ("mean_goals", "mean_delay_s")},
           "hold": {k: summary(report, "hold")[k] for k in ("mean_goals", "mean_delay_s")}}
    if args.airlane:
        out["airlane_trainer_samples_per_s"] = airlane_trainer_rate(args.airlane, args.scenario, args.threads)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
