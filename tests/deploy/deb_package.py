#!/usr/bin/env python3
"""cpack -G DEB builds a .deb of the install tree; dpkg-deb shows the right contents, control
fields and conffiles, and the packaged dogserve runs (--help) from the unpacked tree.

  deb_package.py --build-dir DIR --prefix P --sysconfdir D --version V
"""

import argparse
import glob
import os

import deploy_util as du
import dog_e2e


def main():
    p = argparse.ArgumentParser()
    for flag in ("build-dir", "prefix", "sysconfdir", "version"):
        p.add_argument(f"--{flag}", required=True)
    a = p.parse_args()

    with dog_e2e.temp_dir("dog_deploy_deb_") as out:
        dog_e2e.run(["cpack", "-G", "DEB", "--config",
                     os.path.join(a.build_dir, "CPackConfig.cmake"), "-B", out], timeout_s=120)
        debs = glob.glob(os.path.join(out, "*.deb"))
        du.check(len(debs) == 1, f"expected one .deb, got {debs}")
        deb = debs[0]
        print("package:", os.path.basename(deb), os.path.getsize(deb), "bytes")
        listing = dog_e2e.run(["dpkg-deb", "-c", deb]).stdout
        paths = {line.split()[-1].rstrip("/") if " -> " not in line else
                 line.split(" -> ")[0].split()[-1] for line in listing.splitlines()}
        want = [f".{a.prefix}/bin/dogserve", f".{a.prefix}/bin/dogctl",
                f".{a.sysconfdir}/dogserve/dogserve.yaml",
                f".{a.prefix}/share/dogserve/models",
                f".{a.prefix}/lib/systemd/system/dogserve.service",
                f".{a.prefix}/share/doc/dogserve/operations.md"]
        missing = [w for w in want if w not in paths]
        du.check(not missing, f"missing from the .deb: {missing}\n{listing}")

        info = dog_e2e.run(["dpkg-deb", "-f", deb, "Package", "Version", "Architecture",
                            "Depends", "Maintainer"]).stdout
        print(info, end="")
        fields = dict(line.split(": ", 1) for line in info.splitlines() if ": " in line)
        du.check(fields.get("Package") == "dogserve", info)
        du.check(fields.get("Version") == a.version, info)
        du.check("libgrpc++" in fields.get("Depends", ""),
                 f"Depends lacks the gRPC runtime (shlibdeps): {info}")
        ctrl = os.path.join(out, "control")
        dog_e2e.run(["dpkg-deb", "-e", deb, ctrl])
        with open(os.path.join(ctrl, "conffiles")) as f:
            du.check(f"{a.sysconfdir}/dogserve/dogserve.yaml" in f.read().split(),
                     "configuration is not a conffile")

        root = os.path.join(out, "root")
        dog_e2e.run(["dpkg-deb", "-x", deb, root])
        usage = dog_e2e.run([os.path.join(root, a.prefix.lstrip("/"), "bin/dogserve"), "--help"])
        du.check("--drain-timeout-s" in usage.stdout, usage.stdout)
    print("deb_package: OK")


if __name__ == "__main__":
    du.run_main(main)
