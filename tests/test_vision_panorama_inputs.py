"""eye_vision.panorama: every bad input is refused with a message naming the rule."""

from __future__ import annotations

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision.panorama import Canvas, Compositor, Placement, placements_from_angles, placements_from_model
from eye_vision.panorama.accumulators import BandSum, make_accumulator
from eye_vision.panorama.peer import feature_stitch
from eye_vision.panorama.refinement import refine_placements

CAM = ev.Camera(64, 48, 60.0)
FRAME = np.zeros((48, 64), np.uint8)
PLANT = qc.Plant.thesis()
TL = qc.Timeline.step(0, 4).replace(exposures=[(0.0, 0.01), (0.02, 0.03)])


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"frames": [], "angles": []}, ValueError, "frames is empty"),
    ({"frames": "abc", "angles": [0.0]}, TypeError, "not a numpy array"),
    ({"frames": 5, "angles": [0.0]}, TypeError, "must be a sequence of images"),
    ({"frames": [FRAME, FRAME], "angles": [0.0]}, ValueError, "2 frames but 1 angles"),
    ({"frames": [FRAME, FRAME[:, :60]], "angles": [0.0, 1.0]}, ValueError, "all frames must have one size"),
    ({"frames": [FRAME, FRAME.astype(np.float32)], "angles": [0.0, 1.0]}, TypeError, "one dtype"),
    ({"frames": [FRAME.astype(np.int32)], "angles": [0.0]}, TypeError, "use uint8, uint16, float32"),
    ({"frames": [np.zeros((48, 64, 4), np.uint8)], "angles": [0.0]}, ValueError, r"\(rows, cols, 1\|3\)"),
    ({"frames": [np.zeros((48, 64, 3, 1), np.uint8)], "angles": [0.0]}, ValueError, "an image is"),
    ({"frames": [np.zeros((40, 64), np.uint8)], "angles": [0.0]}, ValueError, "but the camera is 64x48"),
    ({"frames": [np.full((48, 64), np.nan, np.float32)], "angles": [0.0]}, ValueError, "non-finite"),
    ({"frames": [FRAME], "angles": [(0.0, np.inf)]}, ValueError, "angles must be finite"),
    ({"frames": [FRAME], "angles": [(0.0, 1.0, 2.0)]}, ValueError, r"must be \(n_frames, 2\)"),
    ({"frames": [FRAME], "angles": [["a", "b"]]}, ValueError, "angles must be numbers"),
    ({"frames": [FRAME], "angles": [0.0], "plant": PLANT}, ValueError, "not both"),
    ({"frames": [FRAME]}, ValueError, "give angles="),
    ({"frames": [FRAME], "plant": PLANT, "timeline": qc.Timeline.step(0, 4)}, ValueError, "no exposures"),
    ({"frames": [FRAME], "plant": PLANT, "timeline": TL}, ValueError, "1 frames but 2 exposures"),
    ({"frames": [FRAME], "angles": [0.0], "deblur": "wiener"}, ValueError, "deblur needs the model"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "deblur": "wiener", "anchor": "centroid"},
     ValueError, "anchor='centroid' places blurry frames"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "anchor": "middle"}, ValueError,
     "anchor='middle'"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "axis": "roll"}, ValueError, "axis='roll'"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "deblur_options": {"nsr": 0.1}},
     ValueError, "deblur_options given without deblur"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "deblur": "wiener", "deblur_border": "crop"},
     ValueError, "deblur_border='crop'"),
    ({"frames": [FRAME], "angles": [0.0], "projection": "fisheye"}, ValueError, "projection='fisheye'"),
    ({"frames": [FRAME], "angles": [0.0], "blend": "average"}, ValueError, "blend='average'"),
    ({"frames": [FRAME], "angles": [0.0], "bands": 0, "blend": "multiband"}, ValueError, "bands=0"),
    ({"frames": [FRAME], "angles": [0.0], "sharpness": -1.0}, ValueError, "sharpness=-1.0"),
    ({"frames": [FRAME], "angles": [0.0], "interpolation": "nearest"}, ValueError, "interpolation='nearest'"),
    ({"frames": [FRAME], "angles": [0.0], "refine": True}, ValueError, "needs band_deg="),
    ({"frames": [FRAME], "angles": [0.0], "canvas": (0, 0, 10, 10)}, TypeError, "must be a Canvas"),
    ({"frames": [FRAME], "angles": [0.0], "camera": (64, 48)}, TypeError, "eye_vision.Camera"),
    ({"frames": [FRAME] * 2, "plant": "thesis", "timeline": TL},
     TypeError, "plant='thesis' must be a qcontrol.Plant"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": [0, 1]},
     TypeError, r"timeline=\[0, 1\] must be a qcontrol.Timeline"),
    ({"frames": [FRAME], "plant": PLANT, "timeline": TL, "exposures": [0.01]}, TypeError,
     r"exposures\[0\]=0.01 must be an Exposure or a \(start, end\) pair"),
    ({"frames": [FRAME], "plant": PLANT, "timeline": TL, "exposures": 0.01},
     TypeError, "exposures=0.01 must be a sequence"),
    ({"frames": [FRAME], "plant": PLANT, "timeline": TL, "exposures": [("a", 1.0)]},
     ValueError, r"exposures\[0\]: exposure start"),
    ({"frames": [FRAME] * 2, "angles": [0.0, 1.0], "refine": True, "band_deg": [1.0, 1.0, 1.0]}, ValueError,
     "band_deg has 3 values for 2 frames"),
    ({"frames": [FRAME] * 2, "angles": [0.0, 1.0], "refine": True, "band_deg": [1.0, -1.0]}, ValueError,
     r"band_deg\[1\]=-1.0 must be a finite number of degrees >= 0"),
    ({"frames": [FRAME] * 2, "angles": [0.0, 1.0], "refine": True, "band_deg": "1"},
     TypeError, "band_deg='1' must be degrees"),
    ({"frames": [FRAME], "angles": [0.0], "min_overlap": "x"},
     ValueError, "min_overlap='x' must be a finite number"),
    ({"frames": [FRAME], "angles": [0.0], "min_overlap": -1},
     ValueError, "min_overlap=-1 must be a finite number >= 0"),
    ({"frames": [FRAME], "angles": [0.0], "progress": 3}, TypeError, "progress=3 must be None or a callable"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "deblur": "blind"}, ValueError,
     r"deblur='blind' must be None or one of \('wiener', 'richardson_lucy', 'sparse'\)"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "deblur": "wiener", "deblur_options": 1e-3},
     TypeError, "deblur_options=0.001 must be a dict"),
    ({"frames": [FRAME], "angles": [0.0], "refine": "yes"}, TypeError, "refine='yes' must be True or False"),
    ({"frames": [FRAME] * 2, "plant": PLANT, "timeline": TL, "frequency_uncertainty": 2.0}, ValueError,
     "frequency_uncertainty=2.0 must be"),
])
def test_stitch_refuses(kwargs, error, match):
    kwargs.setdefault("camera", CAM)
    with pytest.raises(error, match=match):
        ev.stitch(**kwargs)


def test_stitch_refuses_a_bad_option_before_any_work(monkeypatch):
    # a late option is checked before the frames are placed, deblurred or warped
    import eye_vision.panorama.stitching as stitching

    def no_work(*args, **kwargs):
        raise AssertionError("work started before the options were checked")

    monkeypatch.setattr(stitching, "placements_from_model", no_work)
    monkeypatch.setattr(stitching, "deblur_frames", no_work)
    for bad in ({"progress": 3}, {"min_overlap": -1}, {"band_deg": [1.0] * 3, "refine": True},
                {"interpolation": "nearest"}, {"blend": "average"}):
        with pytest.raises((TypeError, ValueError)) as caught:
            ev.stitch([FRAME] * 2, plant=PLANT, timeline=TL, camera=CAM, deblur="wiener", **bad)
        assert next(iter(bad)) in str(caught.value)


def test_sparse_deblurring_is_offered_by_stitch():
    pano = ev.stitch([FRAME] * 2, plant=PLANT, timeline=TL, camera=CAM, deblur="sparse")
    assert "sparse deblurring" in pano.message


def test_placement_and_canvas_refusals():
    with pytest.raises(ValueError, match="pan_deg=nan must be a finite number"):
        Placement(float("nan"))
    with pytest.raises(ValueError, match="tilt_deg=True"):
        Placement(0.0, True)
    with pytest.raises(ValueError, match="angles shape"):
        placements_from_angles([])
    with pytest.raises(ValueError, match="exposures is empty"):
        placements_from_model(PLANT, TL, [], CAM)
    with pytest.raises(ValueError, match="projection='cone'"):
        Canvas("cone", 60.0, (0.0, 0.0), (0, 0, 10, 10))
    with pytest.raises(ValueError, match="positive width and height"):
        Canvas("plane", 60.0, (0.0, 0.0), (0, 0, 0, 10))
    with pytest.raises(ValueError, match="placements is empty"):
        Canvas.covering([], CAM)
    with pytest.raises(ValueError, match="planar_limit_deg=200"):
        Canvas.covering([Placement(0.0)], CAM, planar_limit_deg=200)


def test_compositor_refusals():
    comp = Compositor(Canvas.covering([Placement(0.0)], CAM), CAM, dtype=np.uint8, channels=1)
    with pytest.raises(TypeError, match="frame dtype float32 differs"):
        comp.add(FRAME.astype(np.float32), Placement(0.0))
    with pytest.raises(ValueError, match="does not match the camera"):
        comp.add(FRAME[:40], Placement(0.0))
    with pytest.raises(ValueError, match="margin=.*leave part"):
        comp.add(FRAME, Placement(0.0), margin=(0, 40))
    with pytest.raises(ValueError, match="channels=2"):
        Compositor(comp.canvas, CAM, dtype=np.uint8, channels=2)
    with pytest.raises(ValueError, match="value_range=-1"):
        Compositor(comp.canvas, CAM, dtype=np.float32, channels=1, value_range=-1.0)
    with pytest.raises(ValueError, match="interpolation='nearest'"):
        Compositor(comp.canvas, CAM, dtype=np.uint8, channels=1, interpolation="nearest")
    with pytest.raises(ValueError, match="blend='x'"):
        make_accumulator("x", (4, 4), 1)
    with pytest.raises(ValueError, match="bands=0"):
        make_accumulator("multiband", (4, 4), 1, bands=0)
    with pytest.raises(ValueError, match="weights='box'"):
        BandSum((4, 4), 1, weights="box")
    with pytest.raises(ValueError, match="deblur returned"):
        comp.add(FRAME, Placement(0.0), deblur=lambda f: f[:10])


def test_refinement_refusals():
    plan = [Placement(0.0), Placement(1.0)]
    canvas = Canvas.covering(plan, CAM)
    with pytest.raises(ValueError, match="2 frames but 1 placements"):
        refine_placements([FRAME, FRAME], plan[:1], CAM, canvas, band_deg=1.0)
    with pytest.raises(ValueError, match="band_deg=-1"):
        refine_placements([FRAME, FRAME], plan, CAM, canvas, band_deg=-1.0)
    with pytest.raises(ValueError, match="axes="):
        refine_placements([FRAME, FRAME], plan, CAM, canvas, band_deg=1.0, axes=("roll",))


def test_peer_refuses_a_single_frame_and_reports_failure():
    with pytest.raises(ValueError, match="needs >= 2"):
        feature_stitch([FRAME])
    result = feature_stitch([np.full((120, 160), 100, np.uint8)] * 2)
    assert not result.success and "cv2.Stitcher" in result.message


def test_a_canvas_too_large_for_memory_is_refused_in_one_line():
    """review11: a focal-length typo (1e9 px) planned a 134-million-column canvas and died with
    MemoryError (179 GiB); now a ValueError naming the size, the limit and focal_length_px."""
    from eye_vision.panorama.projection import MAX_CANVAS_PIXELS
    frames = [np.zeros((48, 64), np.uint8)] * 2
    with pytest.raises(ValueError, match="MAX_CANVAS_PIXELS.*focal_length_px"):
        ev.stitch(frames, angles=[0.0, 3.0], camera=ev.Camera(64, 48, 1e9))
    assert MAX_CANVAS_PIXELS >= 17 * 1600 * 1200   # a 17-frame UVGA sweep still fits
    assert ev.stitch(frames, angles=[0.0, 3.0], camera=CAM).image.shape[0] >= 47
