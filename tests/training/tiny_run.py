"""The training arguments of the tiny CPU runs the training tests make (Alex-32s with heads at
width 8 on 32-cell crops of tests' shards, batch 2, no loader processes)."""
from dogtrain import train


def train_args(data, run, *extra):
    """dogtrain.train arguments for a tiny run on `data` into `run`, then `extra`."""
    return train.parse_args([
        "--data", data, "--out", run, "--arch", "alex_fcn32s", "--width", "8", "--fc-size", "16",
        "--heads", "--batch", "2", "--crop", "32", "--rotate", "--workers", "0", "--log-every",
        "2", "--device", "cpu", *extra])
