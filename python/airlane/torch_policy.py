"""airlane's network as PyTorch modules, with the tensor names of ``airlane export`` (safetensors).

    from airlane.torch_policy import load_module
    net = load_module("policy.safetensors")      # DDMARL or DDMARLAttention, weights loaded
    probs, value = net(x)                        # x: (B, 6 + 8 N) rows as airlane observes them

``read_safetensors`` needs only numpy (the ``safetensors`` package is not in Debian); the modules
need torch (Debian's python3-torch). A test checks both give airlane's own outputs.
"""
import json
import struct

import numpy as np
import torch
import torch.nn as nn

OWN, NB_FEATURES = 6, 8


def read_safetensors(path):
    """(tensors as float32 numpy arrays by name, the string metadata) of a safetensors file"""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack_from("<Q", data, 0)
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    tensors = {}
    for name, t in header.items():
        if t["dtype"] != "F32":
            raise ValueError(f"{path}: tensor {name}: expected F32, got {t['dtype']}")
        lo, hi = t["data_offsets"]
        tensors[name] = np.frombuffer(data, np.float32, (hi - lo) // 4, 8 + n + lo).reshape(t["shape"]).copy()
    return tensors, meta


class DDMARL(nn.Module):
    """the paper's network: the N closest neighbours' block -> FC, [ownship, it] -> 256 -> 256 -> heads"""

    def __init__(self, nb=24, enc=32, hidden=256):
        super().__init__()
        self.encoder, self.fc1, self.fc2 = nn.Linear(nb, enc), nn.Linear(OWN + enc, hidden), nn.Linear(hidden, hidden)
        self.policy, self.value = nn.Linear(hidden, 3), nn.Linear(hidden, 1)

    def forward(self, x):
        e = torch.relu(self.encoder(x[:, OWN:]))
        h = torch.relu(self.fc2(torch.relu(self.fc1(torch.cat([x[:, :OWN], e], 1)))))
        return torch.softmax(self.policy(h), -1), self.value(h)


class Attention(nn.Module):
    """scaled dot-product attention of the ownship over its neighbours (train/mlp.hpp)"""

    def __init__(self, enc=32, heads=2, head_dim=16):
        super().__init__()
        self.heads, self.head_dim = heads, head_dim
        self.embed, self.query = nn.Linear(NB_FEATURES, enc), nn.Linear(OWN, heads * head_dim)
        self.key = nn.Linear(enc, heads * head_dim, bias=False)
        self.value = nn.Linear(enc, heads * head_dim, bias=False)

    def forward(self, own, nb):  # own (B, 6), nb (B, N, 8); a missing neighbour is all zeros
        b, n, _ = nb.shape
        real = nb[..., 1] > 0  # the separation feature: > 0 for every real neighbour
        h = torch.relu(self.embed(nb))
        q = self.query(own).view(b, self.heads, 1, self.head_dim)
        k = self.key(h).view(b, n, self.heads, self.head_dim).transpose(1, 2)
        v = self.value(h).view(b, n, self.heads, self.head_dim).transpose(1, 2)
        s = (q @ k.transpose(-1, -2)) / self.head_dim ** 0.5  # (B, heads, 1, N)
        w = torch.softmax(s.masked_fill(~real[:, None, None, :], float("-inf")), -1)
        w = torch.nan_to_num(w, nan=0.0)  # no neighbour at all: the attended vector is 0
        return (w @ v).reshape(b, -1)


class DDMARLAttention(nn.Module):
    """the trunk of the paper on [ownship, attention(ownship, neighbours)]; any neighbour count"""

    def __init__(self, enc=32, heads=2, head_dim=16, hidden=256):
        super().__init__()
        self.attn = Attention(enc, heads, head_dim)
        self.fc1, self.fc2 = nn.Linear(OWN + heads * head_dim, hidden), nn.Linear(hidden, hidden)
        self.policy, self.value = nn.Linear(hidden, 3), nn.Linear(hidden, 1)

    def forward(self, x):
        own, nb = x[:, :OWN], x[:, OWN:].reshape(len(x), -1, NB_FEATURES)
        h = torch.relu(self.fc2(torch.relu(self.fc1(torch.cat([own, self.attn(own, nb)], 1)))))
        return torch.softmax(self.policy(h), -1), self.value(h)


def load_module(path):
    """the module an exported policy describes, its weights loaded (float32, eval mode)"""
    tensors, meta = read_safetensors(path)
    if meta.get("encoder", "paper") == "attention":
        heads = int(meta["heads"])
        net = DDMARLAttention(tensors["attn.embed.weight"].shape[0], heads, tensors["attn.query.weight"].shape[0] // heads,
                              tensors["fc1.weight"].shape[0])
    else:
        net = DDMARL(tensors["encoder.weight"].shape[1], tensors["encoder.weight"].shape[0], tensors["fc1.weight"].shape[0])
    net.load_state_dict({k: torch.from_numpy(v) for k, v in tensors.items()})
    return net.eval()
