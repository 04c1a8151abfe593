#!/usr/bin/env python3
"""End-to-end pre-labelling: dog_make_recording -> dogserve -> `dogctl label --task baseline`.

Checks that
  * COCO instances JSON and Label Studio tasks JSON match schemas/ (python3-jsonschema), and the
    schemas reject a broken document;
  * every COCO / Label Studio / CVAT polygon is the outer-corner polygon of one object the server
    returned (read from `dogctl replay --out` of the same frames; the corner polygon is recomputed
    here in Python), with its heading and score;
  * CVAT for images 1.1 XML has the expected structure;
  * `dogctl label import` of each of the three files gives the same label planes, equal to the
    rasterisation of the polygons computed here (occupied cells strictly inside -> dynamic).

  label_e2e.py --dogserve BIN --dogctl BIN --make-recording BIN   (DOG_PY_GEN: generated stubs)
"""

import argparse
import copy
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "..", "client", "python"))
sys.path.insert(0, os.environ.get("DOG_PY_GEN", ""))
import dog_e2e  # noqa: E402
import dog_schemas  # noqa: E402
import label_geometry as geo  # noqa: E402
import dogclient  # noqa: E402
from dogclient import recording  # noqa: E402

FRAMES, ROWS, COLS, SEED = 3, 64, 80, 11


def expected_objects(results_path):
    """frame -> sorted list of (vertex set, heading_deg, score) from the server's responses."""
    out, frames = {}, recording.read(results_path).frames
    assert len(frames) == FRAMES, f"replay results hold {len(frames)} frames, expected {FRAMES}"
    for f in frames:
        assert f.result is not None, f"frame {f.grid.frame_index}: no result record"
        out[f.grid.frame_index] = sorted(
            ((geo.corner_polygon(f.grid, o.hull), geo.heading_degrees(o.heading_velocity_rad),
              round(o.score, 5)) for o in f.result.objects), key=lambda t: sorted(t[0]))
    return out, frames


def coco_objects(coco):
    images = {im["id"]: im for im in coco["images"]}
    assert [c["id"] for c in coco["categories"]] == [1], coco["categories"]
    out = {im["frame_index"]: [] for im in coco["images"]}
    for a in coco["annotations"]:
        flat = a["segmentation"][0]
        pts = list(zip(flat[0::2], flat[1::2]))
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        assert a["bbox"] == [min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys)], a
        out[images[a["image_id"]]["frame_index"]].append(
            (geo.vertex_set(pts), a["attributes"]["heading_deg"], round(a["attributes"]["score"], 5)))
    return {k: sorted(v, key=lambda t: sorted(t[0])) for k, v in out.items()}


def labelstudio_objects(tasks):
    out = {}
    for t in tasks:
        (prediction,) = t["predictions"]
        regions, headings = {}, {}
        for r in prediction["result"]:
            if r["type"] == "polygonlabels":
                w, h = r["original_width"], r["original_height"]
                assert (w, h) == (COLS, ROWS), r
                regions[r["id"]] = ([(x * w / 100.0, y * h / 100.0) for x, y in r["value"]["points"]],
                                    r["score"])
            else:
                headings[r["id"]] = r["value"]["number"]
        assert set(headings) <= set(regions), (headings, regions)
        out[t["data"]["frame_index"]] = sorted(
            ((geo.vertex_set(p), headings.get(i), round(s, 5)) for i, (p, s) in regions.items()),
            key=lambda x: sorted(x[0]))
    return out


def cvat_objects(path):
    root = ET.parse(path).getroot()
    assert root.tag == "annotations", root.tag
    assert root.findtext("version") == "1.1", root.findtext("version")
    labels = root.findall("./meta/task/labels/label") or root.findall("./meta/job/labels/label") \
        or root.findall(".//labels/label")
    assert [l.findtext("name") for l in labels] == ["dynamic"], [l.findtext("name") for l in labels]
    names = {a.findtext("name") for a in labels[0].findall("./attributes/attribute")}
    assert {"heading_deg", "score"} <= names, names
    out = {}
    for image in root.findall("image"):
        for key in ("id", "name", "width", "height"):
            assert image.get(key) is not None, f"<image> without {key}"
        assert (int(image.get("width")), int(image.get("height"))) == (COLS, ROWS)
        frame = int(image.get("name").rsplit("frame_", 1)[1].split(".")[0])
        items = []
        for poly in image.findall("polygon"):
            assert poly.get("label") == "dynamic", poly.attrib
            pts = [tuple(float(v) for v in p.split(",")) for p in poly.get("points").split(";")]
            attrs = {a.get("name"): a.text for a in poly.findall("attribute")}
            items.append((geo.vertex_set(pts), int(attrs["heading_deg"]),
                          round(float(attrs["score"]), 5)))
        out[frame] = sorted(items, key=lambda t: sorted(t[0]))
    assert len(out) == FRAMES, f"CVAT XML has {len(out)} images, expected {FRAMES}"
    return out


def expected_labels(frames, objects):
    """[N, H, W]: occupied (BetP >= 0.7) -> 1, occupied and strictly inside a polygon -> 2."""
    planes = []
    for f in frames:
        a = dogclient.grid_to_arrays(f.grid)
        betp = a["occ_mass"] + 0.5 * (1.0 - a["occ_mass"] - a["free_mass"])
        occupied = betp >= np.float32(0.7)
        inside = np.zeros((ROWS, COLS), bool)
        for vertices, _, _ in objects[f.grid.frame_index]:
            ordered = geo.convex_hull(list(vertices))
            inside |= geo.cells_in_polygon(ROWS, COLS, ordered)
        planes.append(np.where(occupied, np.where(inside, 2, 1), 0).astype(np.uint8))
    return np.stack(planes)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogserve", required=True)
    p.add_argument("--dogctl", required=True)
    p.add_argument("--make-recording", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_e2e_label_") as tmp:
        rec = os.path.join(tmp, "input.dogrec")
        results = os.path.join(tmp, "results.dogrec")
        out = os.path.join(tmp, "labels")
        dog_e2e.run([a.make_recording, "--out", rec, "--frames", str(FRAMES), "--rows", str(ROWS),
                     "--cols", str(COLS), "--seed", str(SEED)])
        with dog_e2e.DogServe(a.dogserve) as server:
            dog_e2e.run([a.dogctl, "replay", rec, "--task", "baseline", "--server",
                         server.address, "--out", results], timeout_s=60)
            proc = dog_e2e.run([a.dogctl, "label", rec, "--task", "baseline", "--server",
                                server.address, "--out", out], timeout_s=60)
            print(proc.stdout, end="")

        coco_path = os.path.join(out, "annotations", "instances_default.json")
        tasks_path = os.path.join(out, "labelstudio", "tasks.json")
        cvat_path = os.path.join(out, "cvat", "annotations.xml")
        for i in range(FRAMES):
            png = os.path.join(out, "images", f"frame_{i:06d}.png")
            width, height, _ = dog_e2e.read_png_rgb(png)
            assert (width, height) == (COLS, ROWS), (png, width, height)
        ET.parse(os.path.join(out, "labelstudio", "config.xml"))

        coco = dog_schemas.validate_file(coco_path, "coco_instances.schema.json")
        tasks = dog_schemas.validate_file(tasks_path, "labelstudio_tasks.schema.json")
        broken = copy.deepcopy(coco)
        broken["annotations"].append(dict(coco["annotations"][0], segmentation=[[1, 2, 3, 4]]))
        dog_schemas.assert_rejected(broken, "coco_instances.schema.json", "a 2-point polygon")
        broken = copy.deepcopy(tasks)
        broken[0]["predictions"][0]["result"][0]["value"]["points"][0] = [101.0, 5.0]
        dog_schemas.assert_rejected(broken, "labelstudio_tasks.schema.json", "a point at 101 %")

        expected, frames = expected_objects(results)
        count = sum(len(v) for v in expected.values())
        assert count >= FRAMES, f"only {count} objects in {FRAMES} frames: the check is too weak"
        for name, got in (("COCO", coco_objects(coco)), ("Label Studio", labelstudio_objects(tasks)),
                          ("CVAT", cvat_objects(cvat_path))):
            for frame, objects in expected.items():
                assert got.get(frame) == objects, (
                    f"{name} frame {frame}: polygons differ from the server's objects\n"
                    f"  got      {got.get(frame)}\n  expected {objects}")
            print(f"{name}: {count} polygons match the server's {count} objects")

        truth = expected_labels(frames, expected)
        assert int((truth == 2).sum()) > 0
        for name, path, extra in (("coco", coco_path, []), ("cvat", cvat_path, []),
                                  ("labelstudio", tasks_path, ["--use-predictions"])):
            npy = os.path.join(tmp, f"import_{name}")
            gt = os.path.join(tmp, f"gt_{name}.dogrec")
            dog_e2e.run([a.dogctl, "label", "import", path, "--recording", rec, "--npy", npy,
                         "--out", gt] + extra, timeout_s=60)
            labels = np.load(os.path.join(npy, "labels.npy"))
            index = np.load(os.path.join(npy, "frame_index.npy"))
            assert index.tolist() == list(range(FRAMES)), (name, index)
            assert labels.shape == truth.shape, (name, labels.shape)
            diff = int((labels != truth).sum())
            assert diff == 0, f"label import from {name}: {diff} cells differ from the polygons"
            gt_frames = recording.read(gt).frames
            assert len(gt_frames) == FRAMES and all(f.truth is not None for f in gt_frames), name
            for i, f in enumerate(gt_frames):
                cells = np.frombuffer(f.truth.cell_class, np.uint8).reshape(ROWS, COLS)
                assert np.array_equal(cells, truth[i]), f"{name}: {gt} frame {i} differs"
            print(f"label import ({name}): {int((labels == 2).sum())} dynamic cells, round trip ok")


if __name__ == "__main__":
    main()
