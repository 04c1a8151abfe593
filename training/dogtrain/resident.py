"""Training frames resident on one device and training batches drawn from them there.

`ResidentFrames` copies every frame of a split (raw planes float16, labels, headings) into
device memory once and assembles each batch with tensor operations on that device: the same
random crop, rotation in 10° steps, encoding and occupancy mask as `data.DogDataset` with
`crop` and `rotate`, so the step rate is bound by the network and not by CPU data loaders
(docs/training.md, "On a GPU"). Device memory: 17 bytes per cell and frame (1 600 frames of
600 x 600: 9.8 GB).

Batches have the keys of a `DataLoader` over `DogDataset` (input, target, heading, dynamic,
occupied) on the frames' device; scenario names are left out. The draws come from a CPU
generator seeded at construction: the same seed gives the same frames, crops and angles.
"""
import numpy as np
import torch

from . import augment, encoding
from . import channels as ch


class ResidentFrames:
    def __init__(self, shards, device, combination=2, range_t=20.0, discretize=True, crop=320,
                 rotate=True, seed=0):
        if not shards:
            raise ValueError("shards: expected at least one recording")
        rows, cols = shards[0].labels.shape[1:]
        for shard in shards:
            if shard.labels.shape[1:] != (rows, cols):
                raise ValueError(f"{shard.folder}: grid {shard.labels.shape[1:]} differs from "
                                 f"{(rows, cols)} of {shards[0].folder}; resident frames need "
                                 "one grid size")
        if not (crop and crop % 32 == 0 and crop <= min(rows, cols)):
            raise ValueError(f"crop: expected a multiple of 32 up to the grid's {min(rows, cols)}"
                             f" cells, got {crop}")
        self.device = torch.device(device)
        self.rows, self.cols, self.crop = rows, cols, crop
        self.combination, self.range_t, self.discretize = combination, range_t, discretize
        self.rotate = rotate
        def on_device(arrays, to_cells):
            return torch.cat([to_cells(torch.from_numpy(np.array(a)).to(self.device))
                              for a in arrays])

        # Channels last: a gathered cell reads its 7 values from one place.
        self.planes = on_device((s.planes for s in shards), lambda t: t.permute(0, 2, 3, 1)
                                .reshape(t.shape[0], rows * cols, ch.NUM_CHANNELS))
        self.labels = on_device((s.labels for s in shards), lambda t: t.reshape(t.shape[0], -1))
        self.heading = on_device((s.heading for s in shards), lambda t: t.reshape(t.shape[0], -1))
        self.angles = augment.rotation_angles()
        self.sources = torch.stack([
            torch.from_numpy(augment.source_indices(rows, cols, a).astype(np.int32))
            for a in self.angles]).to(self.device) if rotate else None
        # Per batch only indexed, never rebuilt.
        self._angle_values = torch.tensor(self.angles, dtype=torch.float64, device=self.device)
        self._cos, self._sin = self._angle_values.cos().float(), self._angle_values.sin().float()
        self._offsets = torch.arange(crop, device=self.device)
        self.generator = torch.Generator().manual_seed(seed)
        self._order, self._next = torch.empty(0, dtype=torch.long), 0

    def __len__(self):
        return self.planes.shape[0]

    def draw(self, size):
        """Random (frames, angle indices, first rows, first columns) of one batch: frames
        without replacement within an epoch (as a shuffling DataLoader), the rest uniform."""
        frames = []
        while len(frames) < size:
            if self._next >= len(self._order):
                self._order, self._next = torch.randperm(len(self), generator=self.generator), 0
            take = min(size - len(frames), len(self._order) - self._next)
            frames += self._order[self._next:self._next + take].tolist()
            self._next += take
        angles = torch.randint(len(self.angles), (size,), generator=self.generator)
        r0 = torch.randint(self.rows - self.crop + 1, (size,), generator=self.generator)
        c0 = torch.randint(self.cols - self.crop + 1, (size,), generator=self.generator)
        return torch.tensor(frames), angles, r0, c0

    def batch(self, size):
        return self.assemble(*self.draw(size))

    def assemble(self, frames, angle_index, r0, c0):
        """The batch of crops [r0, r0 + crop) x [c0, c0 + crop) of `frames`, each rotated by
        angles[angle_index] about the grid centre (ignored without rotation). All arguments are
        1-D integer tensors of the batch size."""
        dev = self.device
        frames, angle_index = frames.to(dev), angle_index.to(dev)
        rr = r0.to(dev)[:, None, None] + self._offsets[None, :, None]
        cc = c0.to(dev)[:, None, None] + self._offsets[None, None, :]
        if self.rotate:
            source = self.sources[angle_index[:, None, None], rr, cc].long()
        else:
            source = rr * self.cols + cc
        inside = source >= 0
        source = source.clamp(min=0)
        f = frames[:, None, None]
        planes = torch.where(inside[..., None], self.planes[f, source], 0.0).float()
        planes = planes.permute(0, 3, 1, 2).contiguous()  # [B, 7, n, n]
        labels = torch.where(inside, self.labels[f, source], ch.FREE_OR_UNKNOWN)
        heading = torch.where(inside, self.heading[f, source], 0.0)
        if self.rotate:
            per_sample = angle_index[:, None, None]
            augment.rotate_vectors(planes, self._cos[per_sample], self._sin[per_sample],
                                   channel_axis=1)
            turned = heading.double() + self._angle_values[per_sample]
            heading = torch.where(labels == ch.DYNAMIC, torch.atan2(turned.sin(), turned.cos()),
                                  0.0).to(self.heading.dtype)
        occupied = encoding.occupied_mask(planes)
        dynamic = labels == ch.DYNAMIC
        return {"input": encoding.encode(planes, self.combination, self.range_t, self.discretize),
                "target": dynamic.long(), "heading": heading.float(), "dynamic": dynamic,
                "occupied": occupied}

    def epoch(self, batch_size):
        """One pass: len(self) // batch_size batches (at least one)."""
        return (self.batch(batch_size) for _ in range(max(len(self) // batch_size, 1)))
