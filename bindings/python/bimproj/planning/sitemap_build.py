# SPDX-License-Identifier: Apache-2.0
"""Site map for localisation (DESIGN.md §3.5): the planar surfaces of the structural elements.

Per element: triangles are grouped by coplanarity (normal within ``normal_tol_deg``, every vertex
within ``plane_tol`` of the group's plane), split into edge-connected components, and each
component's boundary (directed edges with no opposite twin, after splitting edges at T-junction
vertices) is chained into rings: the counter-clockwise ring of largest area (seen along the
outward normal) is the outer boundary, clockwise rings inside it are holes — a window leaves a hole
in its wall's face, a door a notch. Faces below ``min_area`` are dropped so slivers (reveals of
thin elements, chamfers) do not pollute the alignment. These per-element loops and the hidden-face
test run in libbimproj (bimproj_faces_extract, bimproj_occluders_hidden_faces), on the model's
tessellation thread count; labels, the ground rule and the map itself stay here.

Labels: walls -> WALL (vertical faces); slabs and coverings -> FLOOR for an upward face at a
storey's floor level, CEILING for a downward face with room below it, else SLAB/COVERING;
doors -> DOOR; windows -> WINDOW; columns -> COLUMN. Anything else is OTHER.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..errors import GeometryError
from ..sitemap import NO_SOLID, HiddenFaces, Label, Occluders, PlanarFace, SiteMap, extract_planar_faces
from .ifcmodel import Element, IfcModel, Progress, class_is

#: IFC class -> kind of surface it provides. Subtypes are included (IfcWallStandardCase is an IfcWall).
STRUCTURAL_CLASSES: dict[str, str] = {
    "IfcWall": "wall",
    "IfcCurtainWall": "wall",
    "IfcSlab": "slab",
    "IfcRoof": "slab",
    "IfcCovering": "covering",
    "IfcColumn": "column",
    "IfcDoor": "door",
    "IfcWindow": "window",
}


@dataclass(frozen=True)
class SiteMapSettings:
    min_area: float = 0.2  #: smallest face kept [m^2]
    normal_tol_deg: float = 1.0  #: coplanar triangles' normals agree within this [deg]
    plane_tol: float = 0.005  #: coplanar triangles' vertices lie within this of the plane [m]
    weld_tol: float = 1e-5  #: vertices closer than this are one [m]
    horizontal_tol_deg: float = 10.0  #: a face is horizontal/vertical within this [deg]
    floor_level_tol: float = 0.3  #: an upward slab face this close to a storey elevation is a floor [m]
    min_room_height: float = 1.8  #: a downward face this far above a storey floor is a ceiling [m]
    classes: tuple[tuple[str, str], ...] = tuple(STRUCTURAL_CLASSES.items())  #: (IFC class, kind)
    keep_other: bool = False  #: keep faces labelled OTHER (e.g. wall tops, hidden against slabs)
    drop_hidden: bool = True  #: drop faces no sensor can see (see hidden_faces)
    hidden_offset: float = 0.01  #: probe points this far in front of a face [m]
    hidden_fraction: float = 0.9  #: a face is hidden when at least this share of its probes is
    hidden_grid: int = 7  #: probes: up to hidden_grid x hidden_grid points over the face


@dataclass(frozen=True)
class SurfaceRecord:
    """One extracted face, as added to the site map."""

    guid: str
    ifc_class: str
    label: Label
    normal: npt.NDArray[np.float64]  #: outward unit normal, bim
    offset: float  #: normal . p = offset [m]
    area: float  #: outer ring minus holes [m^2]
    rings: tuple[npt.NDArray[np.float64], ...]  #: outer ring (CCW about normal), then holes, (K, 3) bim [m]


@dataclass
class SiteMapBuild:
    site_map: SiteMap
    surfaces: list[SurfaceRecord]
    elements: list[Element]  #: the structural elements whose triangles form the mesh
    rejected: list[tuple[str, str]] = field(default_factory=list)  #: (guid, reason) of faces the map refused
    hidden: list[tuple[str, str]] = field(default_factory=list)  #: (guid, why) of faces dropped as hidden

    def labels(self) -> dict[str, int]:
        out: dict[str, int] = defaultdict(int)
        for s in self.surfaces:
            out[s.label.name.lower()] += 1
        return dict(out)


# --------------------------------------------------------------------------------------------
# Geometry


# The per-element loops (weld, coplanar groups, components, boundary rings) run in libbimproj
# (bimproj_faces_extract, elements spread over threads): in Python they were the largest cost of
# an uncached plan after the hidden-face test. tests/python/sitemap_reference.py keeps the numpy
# version they are tested against.


def planar_faces_of(elements: Sequence[Element], s: SiteMapSettings, num_threads: int = 0) -> list[list[PlanarFace]]:
    """Every element's planar faces: per element [(normal, offset, rings (K, 3) [outer, holes...], area)]."""
    return extract_planar_faces([(e.vertices, e.triangles) for e in elements], weld_tol=s.weld_tol,
                                normal_tol_rad=math.radians(s.normal_tol_deg), plane_tol=s.plane_tol,
                                min_area=s.min_area, num_threads=num_threads)


def planar_faces(e: Element, s: SiteMapSettings) -> list[PlanarFace]:
    """The element's planar faces: (normal, offset, rings (K, 3) [outer, holes...], area)."""
    return planar_faces_of([e], s, 1)[0]


# --------------------------------------------------------------------------------------------
# Hidden faces
#
# A face is hidden — and left out of the map, since no LiDAR can ever return from it — when
#  (a) at least ``hidden_fraction`` of probe points placed ``hidden_offset`` in front of it
#      (along its outward normal) lie inside the volume of another structural element: a wall
#      end buried in or butting against the neighbouring wall, a slab edge inside a wall, the
#      part of a face coincident with another element's face (the probe is then just inside
#      the other element), a face lying inside another element; or
#  (b) it is a downward slab/covering face at or below the lowest storey's floor level
#      (+ ``floor_level_tol``): the underside of a ground slab rests on the ground.
# Inside-ness is the generalised winding number of the other element's triangles (robust to
# small gaps in tessellated solids); probes are a grid over the face's polygon, holes excluded.
# Doors and windows never hide other faces (their frames sit in openings, not in front of walls).
# Rule (a) runs in libbimproj (bimproj_occluders_hidden_faces: a box tree over the solids, the
# winding number in C++, faces spread over threads): in Python it was most of an uncached plan
# (67 of 92 s on a 1,000-element tower). tests/python/sitemap_reference.py keeps the numpy
# version the C++ one is tested against.

#: one face to test: (its element's GUID, outward unit normal, rings [outer, holes...] (K, 3) bim)
HiddenFace = tuple[str, npt.NDArray[np.float64], list[npt.NDArray[np.float64]]]
#: rule (a) over many faces at once: (solids, faces, settings, threads) -> per-face counts
HiddenTest = Callable[[Sequence[Element], Sequence[HiddenFace], SiteMapSettings, int], HiddenFaces]


def native_hidden_test(solids: Sequence[Element], faces: Sequence[HiddenFace], s: SiteMapSettings,
                       num_threads: int = 0) -> HiddenFaces:
    """Rule (a) for every face in one libbimproj call; ``by`` indexes ``solids``."""
    key_of: dict[str, int] = {}
    for e in solids:
        key_of.setdefault(e.guid, len(key_of))
    keys = [key_of[e.guid] for e in solids]
    nv = np.cumsum([0] + [len(e.vertices) for e in solids])
    verts = np.concatenate([e.vertices for e in solids]) if solids else np.zeros((0, 3))
    tris = np.concatenate([e.triangles.astype(np.int64).reshape(-1, 3) + nv[k] for k, e in enumerate(solids)]) \
        if solids else np.zeros((0, 3), dtype=np.int64)
    tri_solid = np.concatenate([np.full(len(e.triangles), k, dtype=np.uint32) for k, e in enumerate(solids)]) \
        if solids else np.zeros(0, dtype=np.uint32)
    occ = Occluders(verts, tris, tri_solid, keys)
    return occ.hidden_faces(np.array([f[1] for f in faces]).reshape(-1, 3),
                            [key_of.get(f[0], NO_SOLID) for f in faces], [f[2] for f in faces],
                            grid=s.hidden_grid, offset=s.hidden_offset, num_threads=num_threads)


# --------------------------------------------------------------------------------------------
# Labels


def _kind(model_schema: str, ifc_class: str, classes: Sequence[tuple[str, str]]) -> str | None:
    for cls, kind in classes:
        if class_is(model_schema, ifc_class, cls):
            return kind
    return None


def label_face(kind: str, e: Element, normal: npt.NDArray[np.float64], z: float, storey_z: Sequence[float],
               s: SiteMapSettings) -> Label:
    """The semantic label of one face of an element of ``kind`` (see the module docstring)."""
    horiz = math.cos(math.radians(s.horizontal_tol_deg))
    vert = math.sin(math.radians(s.horizontal_tol_deg))
    up, down, vertical = normal[2] >= horiz, normal[2] <= -horiz, abs(normal[2]) <= vert
    if kind == "wall":
        return Label.WALL if vertical else Label.OTHER
    if kind == "door":
        return Label.DOOR
    if kind == "window":
        return Label.WINDOW
    if kind == "column":
        return Label.COLUMN
    if kind in ("slab", "covering"):
        fallback = Label.SLAB if kind == "slab" else Label.COVERING
        pt = e.predefined_type.upper()
        if up and kind == "covering" and pt not in ("FLOORING", ""):
            return fallback
        if down and kind == "covering" and pt not in ("CEILING", ""):
            return fallback
        if up and (not storey_z or min(abs(z - h) for h in storey_z) <= s.floor_level_tol):
            return Label.FLOOR
        if down and (not storey_z or any(z - h >= s.min_room_height for h in storey_z)):
            return Label.CEILING
        return fallback
    return Label.OTHER


def build_site_map(model: IfcModel, settings: SiteMapSettings | None = None, progress: bool | None = None, *,
                   num_threads: int | None = None, hidden_test: HiddenTest | None = None) -> SiteMapBuild:
    """Extract every structural surface of ``model`` into a :class:`bimproj.SiteMap` with its mesh.

    ``num_threads``: threads of the hidden-face test (None: the model's tessellation threads,
    0 = every core). ``hidden_test`` replaces the native rule (a) (tests: the Python reference)."""
    if num_threads is None:
        num_threads = model.settings.num_threads
    s = settings or SiteMapSettings()
    structural = [(e, k) for e in model.elements if (k := _kind(model.schema, e.ifc_class, s.classes)) is not None]
    storey_z = [st.elevation for st in model.storeys]
    m = SiteMap()
    m.source = f"{os.path.basename(str(model.path))} sha256:{model.sha256[:16]}"
    records: list[SurfaceRecord] = []
    rejected: list[tuple[str, str]] = []
    hidden: list[tuple[str, str]] = []
    solids = [e for e, k in structural if k in ("wall", "slab", "covering", "column")]
    ground_z = min(storey_z) + s.floor_level_tol if storey_z else None
    horiz = math.cos(math.radians(s.horizontal_tol_deg))
    bar = Progress("extracting surfaces", len(structural), progress)
    # Every face first (labels and the ground rule (b)), then rule (a) for all of them in one
    # native call, then the map in the original order: element by element, face by face.
    kept: list[tuple[Element, Label, npt.NDArray[np.float64], float, list[npt.NDArray[np.float64]], float]] = []
    fate: list[str | None] = []  # per kept face: None = to test, else why it is hidden already
    all_faces = planar_faces_of([e for e, _ in structural], s, num_threads)
    for i, (e, kind) in enumerate(structural):
        for nrm, off, rings, area in all_faces[i]:
            z = float(rings[0][:, 2].sum() / len(rings[0]))  # np.mean's sum and division, without its overhead
            lab = label_face(kind, e, nrm, z, storey_z, s)
            if lab == Label.OTHER and not s.keep_other:
                continue
            kept.append((e, lab, nrm, off, rings, area))
            ground = s.drop_hidden and kind in ("slab", "covering") and ground_z is not None \
                and nrm[2] <= -horiz and z <= ground_z
            fate.append(f"{lab.name.lower()} face at z={z:.3f} m rests on the ground" if ground else None)
        bar.update(i + 1)
    bar.close()
    test_ids = [fi for fi, f in enumerate(fate) if f is None] if s.drop_hidden and solids else []
    if test_ids:
        res = (hidden_test or native_hidden_test)(
            solids, [(kept[fi][0].guid, kept[fi][2], kept[fi][4]) for fi in test_ids], s, num_threads)
        share = res.share()
        for j, fi in enumerate(test_ids):
            if share[j] >= s.hidden_fraction:
                e, lab, _, _, _, area = kept[fi]
                by = solids[int(res.by[j])].guid if res.by[j] != NO_SOLID else ""  # none: hidden_fraction 0
                fate[fi] = f"{lab.name.lower()} face ({area:.2f} m^2) {share[j]:.0%} inside or against {by}"
    for (e, lab, nrm, off, rings, area), why in zip(kept, fate, strict=True):
        if why is not None:
            hidden.append((e.guid, why))
            continue
        verts = np.concatenate(rings) if len(rings) > 1 else rings[0]
        starts = [0]
        for r in rings[:-1]:  # a list sum, not np.cumsum: 30 us a call on tiny lists, 2,255 calls on the tower
            starts.append(starts[-1] + len(r))
        try:
            m.add_surface(e.guid, lab, verts, ifc_class=e.ifc_class, ring_start=starts,
                          plane_tol=max(0.01, 2 * s.plane_tol))
        except GeometryError as err:
            rejected.append((e.guid, str(err)))
            continue
        records.append(SurfaceRecord(e.guid, e.ifc_class, lab, nrm, off, area, tuple(rings)))
    if structural:
        elems = [e for e, _ in structural]
        nv = np.cumsum([0] + [len(e.vertices) for e in elems])
        verts = np.concatenate([e.vertices for e in elems])
        tris = np.concatenate([e.triangles.astype(np.int64) + nv[k] for k, e in enumerate(elems)])
        tri_el = np.concatenate([np.full(len(e.triangles), k, dtype=np.uint32) for k, e in enumerate(elems)])
        m.set_mesh(verts, tris, tri_el, [e.guid for e in elems])
    return SiteMapBuild(m, records, [e for e, _ in structural], rejected, hidden)
