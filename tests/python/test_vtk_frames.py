"""The ParaView files read by VTK itself (python3-vtk9): every grains and
contacts .vtp of the run, with the right counts and fields, and the .pvd
collections that list them in time."""
import numpy as np
import pytest

import vtk  # python3-vtk9 (Makefile DEB_PACKAGES); never skipped
from vtk.util.numpy_support import vtk_to_numpy

from conftest import FRAMES_EXPECTED, xyz_frames

FLOAT32 = 1e-6  # relative precision of the VTK arrays


def read_vtp(path):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    return reader.GetOutput()


def read_collection(path):
    """(timestep, file) of every DataSet of a .pvd, with VTK's XML parser."""
    parser = vtk.vtkXMLDataParser()
    parser.SetFileName(str(path))
    assert parser.Parse() == 1, f"{path} is not well-formed XML"
    root = parser.GetRootElement()
    assert root.GetName() == "VTKFile" and root.GetAttribute("type") == "Collection"
    collection = root.GetNestedElement(0)
    assert collection.GetName() == "Collection"
    entries = []
    for k in range(collection.GetNumberOfNestedElements()):
        entry = collection.GetNestedElement(k)
        assert entry.GetName() == "DataSet"
        entries.append((float(entry.GetAttribute("timestep")), entry.GetAttribute("file")))
    return entries


@pytest.mark.parametrize("kind", ["grains", "contacts"])
def test_collection_lists_every_frame_in_time(frames_run, kind):
    entries = read_collection(frames_run / f"{kind}.pvd")
    frames = xyz_frames(frames_run)
    assert len(entries) == len(frames) == FRAMES_EXPECTED
    assert [t for t, _ in entries] == pytest.approx([f[0] for f in frames], rel=1e-11)
    assert all(np.diff([t for t, _ in entries]) > 0)
    assert [name for _, name in entries] == [f"frames/{kind}_{k:06d}.vtp"
                                             for k in range(FRAMES_EXPECTED)]
    assert len(list((frames_run / "frames").glob(f"{kind}_*.vtp"))) == FRAMES_EXPECTED


def test_grain_points_carry_radius_velocity_and_spin(frames_run):
    for (_, name), (_, x, r, v, _) in zip(read_collection(frames_run / "grains.pvd"),
                                       xyz_frames(frames_run)):
        poly = read_vtp(frames_run / name)
        assert poly.GetNumberOfPoints() == len(r) == 120
        assert poly.GetNumberOfVerts() == 120  # drawn as points
        data = poly.GetPointData()
        assert vtk_to_numpy(poly.GetPoints().GetData()) == pytest.approx(x, rel=FLOAT32, abs=1e-6)
        assert vtk_to_numpy(data.GetArray("radius")) == pytest.approx(r, rel=FLOAT32)
        assert vtk_to_numpy(data.GetArray("velocity")) == pytest.approx(v, rel=1e-5, abs=1e-7)
        assert vtk_to_numpy(data.GetArray("omega")).shape == (120, 3)


def test_contact_lines_carry_the_force_of_each_contact(frames_run):
    table = np.genfromtxt(frames_run / "contacts.csv", delimiter=",", names=True)
    for k, (_, name) in enumerate(read_collection(frames_run / "contacts.pvd")):
        rows = table[table["frame"] == k]
        poly = read_vtp(frames_run / name)
        assert len(rows) > 100  # ~ 3.5 contacts per grain carry force
        assert poly.GetNumberOfLines() == len(rows)
        assert poly.GetNumberOfPoints() == 2 * len(rows)
        cells = poly.GetCellData()
        assert vtk_to_numpy(cells.GetArray("fn")) == pytest.approx(rows["fn"], rel=1e-5, abs=1e-9)
        assert vtk_to_numpy(cells.GetArray("ft")) == pytest.approx(rows["ft"], rel=1e-5, abs=1e-9)
        force = np.column_stack([rows["fx"], rows["fy"], rows["fz"]])
        assert vtk_to_numpy(cells.GetArray("force")) == pytest.approx(force, rel=1e-5, abs=1e-7)
        # each segment joins grain i to the contacting image of j, through the contact point
        ends = vtk_to_numpy(poly.GetPoints().GetData()).reshape(-1, 2, 3)
        point = np.column_stack([rows["px"], rows["py"], rows["pz"]])
        along = np.cross(ends[:, 1] - ends[:, 0], point - ends[:, 0])
        assert np.abs(along).max() < 1e-4
        assert (rows["fn"] > 0).all() and (rows["ft"] >= 0).all()
