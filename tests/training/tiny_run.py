"""The training arguments of the tiny CPU runs the training tests make (Alex-32s with heads at
width 8 on 32-cell crops of tests' shards, batch 2, no loader processes)."""
import os

import shards
from dogtrain import export, train


def train_args(data, run, *extra):
    """dogtrain.train arguments for a tiny run on `data` into `run`, then `extra`."""
    return train.parse_args([
        "--data", data, "--out", run, "--arch", "alex_fcn32s", "--width", "8", "--fc-size", "16",
        "--heads", "--batch", "2", "--crop", "32", "--rotate", "--workers", "0", "--log-every",
        "2", "--device", "cpu", *extra])


def exported_tiny_model(root, run_name, *export_extra):
    """Writes the 64 x 64 test shards to root/data, trains a 4-iteration tiny run into
    root/run_name and exports it to root/models/alex_fcn32s/1 (then `export_extra`). Returns
    (data dir, run dir, model dir)."""
    data = os.path.join(root, "data")
    shards.write_dataset(data, rows=64, cols=64, frames=4)
    run = os.path.join(root, run_name)
    train.train(train_args(data, run, "--iters", "4"))
    model_dir = os.path.join(root, "models", "alex_fcn32s", "1")
    export.main(["--checkpoint", os.path.join(run, "checkpoint.pt"), "--out", model_dir,
                 "--rows", "64", "--cols", "64", *export_extra])
    return data, run, model_dir
