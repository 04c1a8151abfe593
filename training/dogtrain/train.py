"""Training of one FCN configuration (thesis chapter 3, Table 5.9 as the default recipe).

    python3 -m dogtrain.train --data DATASET --arch vgg_fcn32s --out runs/vgg32 [--heads] ...

Seeded and reproducible (same seed, same data, same device -> same weights on the CPU); prints
progress; writes checkpoint.pt, history.json and learning_curve.png into --out.

Long runs can be cut into slices: --stop-after-s ends this invocation early with a checkpoint
(optimizer state, iteration, training time and history included) and --resume continues from it,
with the iteration count, the time budget and the learning-rate policy carried over. The
checkpoint is also rewritten every --checkpoint-every-s seconds, so a killed run keeps its work.
"""
import argparse
import json
import os
import random
import time

import numpy as np
import torch
from torch.utils.data import DataLoader

from . import conv1, data, distill, losses, nets, plots, resident, warm_start


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", required=True,
                   help="dataset directory (manifest.json); several separated by commas train "
                        "on the union, e.g. simulator shards plus `dogctl label --auto` shards")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--arch", default="vgg_fcn32s", choices=nets.ARCHS)
    p.add_argument("--width", type=int, default=16, help="channels of the first stage (VGG: 64)")
    p.add_argument("--fc-size", type=int, default=256, help="channels of fc6/fc7 (VGG: 4096)")
    p.add_argument("--fc6-kernel", type=int, default=3, help="fc6 kernel size (VGG: 7)")
    p.add_argument("--alex-conv1-stride", type=int, default=4, choices=conv1.ALEX_STRIDES,
                   help="AlexNet's first convolution (11x11): stride 4 as in AlexNet, or 2 "
                        "followed by a 3x3/2 max pool (the same weights; finer for objects of a "
                        "few cells, docs/training.md)")
    p.add_argument("--heads", action="store_true", help="add the sin/cos orientation heads")
    p.add_argument("--no-batch-norm", dest="batch_norm", action="store_false",
                   help="train without batch normalisation (the thesis' pre-trained nets had "
                        "none; from scratch they stay at the class prior, docs/training.md)")
    p.add_argument("--encoding", type=int, default=2, choices=[1, 2, 3, 4, 5],
                   help="thesis input combination (§3.1.1)")
    p.add_argument("--range", type=float, default=20.0, dest="range_t", help="input range t")
    p.add_argument("--no-discretize", action="store_true", help="skip 8-bit discretisation")
    p.add_argument("--weight", type=float, default=40.0, help="dynamic class weight (§3.1.6)")
    p.add_argument("--orientation-weight", type=float, default=1.0)
    p.add_argument("--loss-cells", default="occupied", choices=["occupied", "all"],
                   help="cells the segmentation loss sees: the DOG-occupied ones (the cells that "
                        "are evaluated and that refinement keeps) or every cell as in the thesis")
    p.add_argument("--lr", type=float, default=3.6e-4)
    p.add_argument("--lr-policy", default="step", choices=["fixed", "step"],
                   help="step: lr for the first half, lr/10 afterwards (§3.1.5)")
    p.add_argument("--optimizer", default="adam", choices=["adam", "sgd"])
    p.add_argument("--iters", type=int, default=2000)
    p.add_argument("--time-budget-s", type=float, default=0.0,
                   help="stop after this many seconds of training even before --iters (the "
                        "step policy's drop then comes at half the budget); 0: no limit")
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--crop", type=int, default=256, help="training crop (multiple of 32; 0: full)")
    p.add_argument("--rotate", action="store_true", help="rotation augmentation in 10° steps")
    p.add_argument("--zoom", type=int, default=0, help="zoom crop size in cells (§3.1.4); 0 off")
    p.add_argument("--splits", default="train", help="comma-separated training splits")
    p.add_argument("--init", default="", help="checkpoint to initialise from (incremental 32s->16s)")
    p.add_argument("--init-onnx", default="",
                   help="exported model.onnx of the same configuration to continue from (its "
                        "weights, batch norms frozen as the identity: dogtrain.warm_start); "
                        "give it again with --resume, which keeps the batch norms frozen")
    p.add_argument("--teacher", default="",
                   help="exported model.onnx to distil from (dogtrain.distill): the segmentation "
                        "loss becomes (1 - a) * hard + a * distillation; same input encoding, "
                        "range and 8-bit setting as the run; give it again with --resume")
    p.add_argument("--distill-weight", type=float, default=0.5,
                   help="a, the share of the distillation loss (0..1) when --teacher is given")
    p.add_argument("--distill-temperature", type=float, default=2.0,
                   help="softmax temperature of teacher and student in the distillation loss")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--resident", action="store_true",
                   help="hold the training frames in device memory and assemble the batches "
                        "there (crops and rotations as the data loaders make them; needs --crop)")
    p.add_argument("--resume", default="",
                   help="checkpoint of an unfinished run (--stop-after-s) to continue")
    p.add_argument("--stop-after-s", type=float, default=0.0,
                   help="end this invocation after this many seconds of training with a "
                        "resumable checkpoint; 0: run to the end")
    p.add_argument("--checkpoint-every-s", type=float, default=120.0,
                   help="rewrite checkpoint.pt this often during training; 0: only at the end")
    p.add_argument("--amp", action="store_true", help="bf16 autocast on CUDA")
    p.add_argument("--log-every", type=int, default=50)
    return p.parse_args(argv)


def check_args(args):
    """Raises ValueError naming the first argument out of its range."""
    if not 0.0 <= args.distill_weight <= 1.0:
        raise ValueError(f"--distill-weight is {args.distill_weight:g}; expected 0..1")
    if args.distill_temperature <= 0.0:
        raise ValueError(f"--distill-temperature is {args.distill_temperature:g}; expected > 0")


def check_same_distillation(args, trained, path):
    """Raises ValueError when a resumed run would change its distillation (teacher, weight,
    temperature) against the checkpoint's config `trained`, naming the flag and both values."""
    checks = [("--teacher", "teacher", "")]
    if args.teacher:  # the weight and temperature mean nothing without a teacher
        checks += [("--distill-weight", "distill_weight", 0.5),
                   ("--distill-temperature", "distill_temperature", 2.0)]
    for flag, key, default in checks:
        before, now = trained.get(key, default), getattr(args, key)
        if before != now:
            raise ValueError(f"--resume {path}: trained with {flag} {before!r}; this invocation "
                             f"gives {now!r} (give the same to continue the run)")


def seed_everything(seed):
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def make_net(args):
    return nets.from_config(vars(args))


def load_init(net, path):
    """Copies every parameter whose name and shape match (32s -> 16s -> 8s initialisation)."""
    state = torch.load(path, map_location="cpu")["model"]
    own = net.state_dict()
    copied = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    own.update(copied)
    net.load_state_dict(own)
    return len(copied)


def progress(args, it, elapsed_s):
    """Fraction of the training done: iterations, or wall-clock time under --time-budget-s,
    whichever is further."""
    done = it / args.iters
    if args.time_budget_s > 0:
        done = max(done, elapsed_s / args.time_budget_s)
    return done


def learning_rate(args, fraction):
    """The learning rate once `fraction` of the training is done (fixed, or step: lr for the
    first half, lr / 10 afterwards, §3.1.5)."""
    if args.lr_policy == "fixed" or fraction < 0.5:
        return args.lr
    return args.lr / 10.0


def batches(args, device, seed):
    """An iterable of epochs, each an iterable of training batches."""
    shards = data.open_splits(args.data.split(","), args.splits.split(","))
    if args.resident:
        if args.zoom:
            raise ValueError("--resident: zoom is not supported; leave out --zoom or --resident")
        frames = resident.ResidentFrames(shards, device, args.encoding, args.range_t,
                                         not args.no_discretize, crop=args.crop,
                                         rotate=args.rotate, seed=seed)
        print(f"{len(frames)} training frames resident on {device}", flush=True)
        while True:
            yield frames.epoch(args.batch)
    dataset = data.DogDataset(shards, args.encoding, args.range_t, not args.no_discretize,
                              crop=args.crop or None, rotate=args.rotate, zoom=args.zoom or None,
                              seed=seed)
    gen = torch.Generator().manual_seed(seed)
    loader = DataLoader(dataset, batch_size=args.batch, shuffle=True, drop_last=True,
                        num_workers=args.workers, generator=gen, persistent_workers=args.workers > 0)
    while True:
        yield loader


def forward(net, teacher, x, amp):
    """The net's outputs (float32) for batch `x` and the teacher's score logits (None without a
    teacher), under bf16 autocast when `amp` and `x` is on CUDA."""
    if amp and x.is_cuda:
        with torch.autocast(device_type="cuda", dtype=torch.bfloat16):
            return forward(net, teacher, x, False)
    out = {k: v.float() for k, v in net(x).items()}
    if teacher is None:
        return out, None
    with torch.no_grad():
        return out, teacher.net(x)["score"].float()


def new_window(device):
    """Running sums since the last log line, kept on the device (no host sync per step)."""
    losses_ = ("loss", "seg", "ori", "distill")
    return {k: torch.zeros((), device=device, dtype=torch.float64 if k in losses_ else torch.int64)
            for k in (*losses_, "tp", "fp", "fn", "tn")}


def save_checkpoint(args, net, opt, it, elapsed, history, finished):
    config = {k: v for k, v in vars(args).items()}
    config["iterations_done"] = it
    config["training_seconds"] = elapsed
    path = os.path.join(args.out, "checkpoint.pt")
    torch.save({"model": net.state_dict(), "config": config, "optimizer": opt.state_dict(),
                "history": history, "finished": finished}, path + ".tmp")
    os.replace(path + ".tmp", path)
    return config


def train(args):
    check_args(args)
    seed_everything(args.seed)
    os.makedirs(args.out, exist_ok=True)
    torch.backends.cudnn.benchmark = args.device.startswith("cuda")
    net = make_net(args).to(args.device)
    if args.init:
        print(f"initialised {load_init(net, args.init)} tensors from {args.init}", flush=True)
    if args.init_onnx and not args.resume:  # a resumed run's weights come from its checkpoint
        loaded = warm_start.load_onnx_weights(net, args.init_onnx, vars(args))
        if loaded.conv1_change:
            exported, run = loaded.conv1_change
            print(f"warm start: conv1 {exported} in the export, {run} in this run (the same "
                  "weights, sampled at the new stride)", flush=True)
        print(f"warm start: {loaded.copied} tensors from {args.init_onnx}, batch norms frozen",
              flush=True)
    teacher = None
    if args.teacher:
        teacher = distill.load_teacher(args.teacher, vars(args), args.device)
        print(f"distilling from {args.teacher} ({teacher.architecture}): weight "
              f"{args.distill_weight:g}, temperature {args.distill_temperature:g}", flush=True)
    if args.optimizer == "adam":
        opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    else:
        opt = torch.optim.SGD(net.parameters(), lr=args.lr, momentum=0.99, weight_decay=5e-4)
    history, it, done_before = [], 0, 0.0
    if args.resume:
        state = torch.load(args.resume, map_location=args.device)
        if "optimizer" not in state:
            raise ValueError(f"--resume {args.resume}: no optimizer state; expected a checkpoint "
                             "written by this version of dogtrain.train")
        check_same_distillation(args, state["config"], args.resume)
        net.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        history = state["history"]
        it = state["config"]["iterations_done"]
        done_before = state["config"]["training_seconds"]
        print(f"resumed {args.resume} at iteration {it} ({done_before:.0f} s trained)", flush=True)
    # A resumed slice draws a different but reproducible sample order.
    epochs = batches(args, args.device, args.seed + it)
    start = time.time()
    last_save = start
    elapsed = lambda: done_before + time.time() - start  # noqa: E731 (training seconds so far)
    window, window_n = new_window(args.device), 0
    net.train()
    if args.init_onnx:
        warm_start.freeze_batch_norm(net)
    stopped = finished = False
    while not (stopped or finished):
        for batch in next(epochs):
            fraction = progress(args, it, elapsed())
            if fraction >= 1.0:
                finished = True
                break
            if args.stop_after_s and time.time() - start >= args.stop_after_s:
                stopped = True
                break
            lr = learning_rate(args, fraction)
            for g in opt.param_groups:
                g["lr"] = lr
            x = batch["input"].to(args.device, non_blocking=True)
            target = batch["target"].to(args.device, non_blocking=True)
            occ = batch["occupied"].to(args.device, non_blocking=True)
            loss_target = target if args.loss_cells == "all" else \
                torch.where(occ, target, torch.full_like(target, 255))
            out, teacher_score = forward(net, teacher, x, args.amp)
            seg = losses.weighted_segmentation_loss(out["score"], loss_target, args.weight)
            loss = seg
            dist = torch.zeros((), device=x.device)
            if teacher:
                dist = losses.distillation_loss(out["score"], teacher_score, loss_target != 255,
                                                args.distill_temperature)
                loss = (1.0 - args.distill_weight) * seg + args.distill_weight * dist
            ori = torch.zeros((), device=x.device)
            if args.heads:
                ori = losses.orientation_loss(out["sin"][:, 0], out["cos"][:, 0],
                                              batch["heading"].to(args.device),
                                              batch["dynamic"].to(args.device))
                loss = loss + args.orientation_weight * ori
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            with torch.no_grad():
                pred = out["score"].argmax(1) == 1
                truth = target == 1
                window["tp"] += (pred & truth & occ).sum()
                window["fp"] += (pred & ~truth & occ).sum()
                window["fn"] += (~pred & truth & occ).sum()
                window["tn"] += (~pred & ~truth & occ).sum()
                window["loss"] += loss.detach()
                window["seg"] += seg.detach()
                window["ori"] += ori.detach()
                window["distill"] += dist.detach()
            window_n += 1
            it += 1
            if it % args.log_every == 0 or it == args.iters:
                history.append(summarise(window, window_n, it, elapsed()))
                h = history[-1]
                fraction = progress(args, it, h["seconds"])
                eta = h["seconds"] / max(fraction, 1e-9) * (1.0 - fraction)
                print(f"iter {it}/{args.iters} loss {h['loss']:.4f} acc {h['accuracy']:.4f} "
                      f"prec {h['precision']:.4f} rec {h['recall']:.4f} "
                      f"lr {lr:.2e} eta {max(eta, 0.0):.0f}s", flush=True)
                window, window_n = new_window(args.device), 0
            if args.checkpoint_every_s and time.time() - last_save >= args.checkpoint_every_s:
                save_checkpoint(args, net, opt, it, elapsed(), history, False)
                last_save = time.time()
    if window_n:  # the iterations since the last log line (a time budget ended the run)
        history.append(summarise(window, window_n, it, elapsed()))
    config = save_checkpoint(args, net, opt, it, elapsed(), history, finished)
    with open(os.path.join(args.out, "history.json"), "w", encoding="utf-8") as f:
        json.dump({"config": config, "history": history, "finished": finished}, f, indent=1)
    plots.learning_curve(history, os.path.join(args.out, "learning_curve.png"),
                         title=f"{args.arch} (encoding {args.encoding}, t={args.range_t})")
    if stopped:
        print(f"stopped at iteration {it} after {elapsed():.0f} s of training; continue with "
              f"--resume {os.path.join(args.out, 'checkpoint.pt')}", flush=True)
    return net, history


def summarise(w, n, it, elapsed):
    n = max(n, 1)
    tp, fp, fn, tn = (int(w[k]) for k in ("tp", "fp", "fn", "tn"))
    total = max(tp + fp + fn + tn, 1)
    return {"iter": it, "seconds": elapsed, "loss": float(w["loss"]) / n,
            "seg_loss": float(w["seg"]) / n, "orientation_loss": float(w["ori"]) / n,
            "distill_loss": float(w["distill"]) / n,
            "accuracy": (tp + tn) / total, "precision": tp / (tp + fp) if tp + fp else 0.0,
            "recall": tp / (tp + fn) if tp + fn else 0.0}


def main(argv=None):
    train(parse_args(argv))


if __name__ == "__main__":
    main()
