"""Checks the rigid-cluster labels in the VTK series of `jamkit report --vtk --clusters` against
`jamkit rigidity --clusters --json` of the same states.

usage: check_vtk_clusters.py VTK_DIR RUN.h5 JAMKIT N_STATES

Per state k: the contacts' cell data `cluster` equals the JSON's contact_cluster; the disks'
point data `cluster` is, recomputed here from contact_cluster and cluster_size, the largest
cluster among each disk's contacts (ties: the lower id; -1 without one); `in_largest` is 1
exactly for the disks whose cluster is the largest (lowest id of the largest size). Also checks
that some state has a cluster of 3 or more disks (the labels are not all trivial).
"""
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

vtk_dir, run, jamkit, n_states = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])


def array(path, section, name):
    root = ET.parse(path).getroot()
    node = root.find("PolyData/Piece/" + section)
    for a in node.findall("DataArray"):
        if a.get("Name") == name:
            return [int(v) for v in (a.text or "").split()]
    raise AssertionError(f"{path}: no {section} array {name}")


def contacts_of(path):
    return array(path, "CellData", "i"), array(path, "CellData", "j")


nontrivial = False
with tempfile.TemporaryDirectory() as tmp:
    for k in range(n_states):
        out = os.path.join(tmp, f"r{k}.json")
        r = subprocess.run([jamkit, "-q", "rigidity", run, "--state", str(k), "--clusters", "--json", out],
                           capture_output=True, text=True)
        assert r.returncode == 0, (k, r.stdout, r.stderr)
        c = json.load(open(out))["clusters"]
        cc, size = c["contact_cluster"], c["cluster_size"]
        disks = os.path.join(vtk_dir, f"state_{k}_disks.vtp")
        conts = os.path.join(vtk_dir, f"state_{k}_contacts.vtp")
        assert array(conts, "CellData", "cluster") == cc, k
        ci, cj = contacts_of(conts)
        pc = array(disks, "PointData", "cluster")
        want = [-1] * len(pc)
        for q, idc in enumerate(cc):
            if idc < 0:
                continue
            for d in (ci[q], cj[q]):
                w = want[d]
                if w < 0 or size[idc] > size[w] or (size[idc] == size[w] and idc < w):
                    want[d] = idc
        assert pc == want, k
        largest = max(size) if size else 0
        lid = size.index(largest) if size else -1
        assert array(disks, "PointData", "in_largest") == [1 if x == lid and lid >= 0 else 0 for x in pc], k
        assert largest == c["largest_size"], k
        nontrivial = nontrivial or largest >= 3
assert nontrivial, "every cluster has fewer than 3 disks: the labels are not tested"
print("vtk cluster labels ok:", n_states, "states")
