"""ctypes bindings for libgridlight (the Gridlight C ABI), standard library only.

Mirrors gridlight.h: opaque handles become small classes that free themselves, status codes become
GridlightError with the library's message, option and result structs are ctypes Structures with
struct_size set. Load a specific library with GRIDLIGHT_LIBRARY=/path/to/libgridlight.so.0.
"""
import ctypes
import ctypes.util
import os

_lib_path = os.environ.get("GRIDLIGHT_LIBRARY") or ctypes.util.find_library("gridlight") or "libgridlight.so.0"
_lib = ctypes.CDLL(_lib_path)

PIXEL_GRAY8, PIXEL_BGR8, PIXEL_RGB8, PIXEL_RGBA8, PIXEL_YUYV = 1, 2, 3, 4, 5
PROJECT_NOTHING, PROJECT_WHITE, PROJECT_PATTERN = 0, 1, 2
SHAPE_AXES, SHAPE_CUBE, SHAPE_GRID = 1, 2, 3


class GridlightError(RuntimeError):
    def __init__(self, status, function):
        self.status = status
        message = _lib.gridlight_last_error_message().decode()
        super().__init__(f"{function}: {_lib.gridlight_status_string(status).decode()}: {message}")


class ImageView(ctypes.Structure):
    _fields_ = [("data", ctypes.c_void_p), ("width", ctypes.c_int32), ("height", ctypes.c_int32),
                ("stride_bytes", ctypes.c_int32), ("pixel_format", ctypes.c_int32), ("timestamp", ctypes.c_double)]


class Pose(ctypes.Structure):
    _fields_ = [("rotation", ctypes.c_double * 9), ("translation", ctypes.c_double * 3)]


class Intrinsics(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int32), ("height", ctypes.c_int32), ("fx", ctypes.c_double), ("fy", ctypes.c_double),
                ("cx", ctypes.c_double), ("cy", ctypes.c_double), ("distortion_count", ctypes.c_int32),
                ("reserved", ctypes.c_int32), ("distortion", ctypes.c_double * 12)]


class _Sized(ctypes.Structure):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.struct_size = ctypes.sizeof(self)


class VirtualRigOptions(_Sized):
    _fields_ = [("struct_size", ctypes.c_uint32), ("scene_path", ctypes.c_char_p), ("data_dir", ctypes.c_char_p),
                ("supersampling", ctypes.c_int32), ("read_noise", ctypes.c_float), ("seed", ctypes.c_uint64)]

    def __init__(self, **kwargs):
        kwargs.setdefault("read_noise", -1.0)
        super().__init__(**kwargs)


class ScanInfo(_Sized):
    _fields_ = [("struct_size", ctypes.c_uint32), ("candidates", ctypes.c_int32), ("decoded", ctypes.c_int32),
                ("amended", ctypes.c_int32), ("rejected", ctypes.c_int32), ("triangulated", ctypes.c_int32),
                ("triangles", ctypes.c_int32), ("map_points", ctypes.c_int32), ("milliseconds", ctypes.c_double)]


class FrameResult(_Sized):
    _fields_ = [("struct_size", ctypes.c_uint32), ("state", ctypes.c_int32), ("reason", ctypes.c_int32),
                ("has_pose", ctypes.c_int32), ("keypoints", ctypes.c_int32), ("matches", ctypes.c_int32),
                ("inliers", ctypes.c_int32), ("reserved", ctypes.c_int32), ("rms_px", ctypes.c_double),
                ("cam_from_world", Pose), ("timestamp", ctypes.c_double), ("milliseconds", ctypes.c_double),
                # Added in 0.4 (the library fills what an older, smaller struct has room for).
                ("pose_source", ctypes.c_int32), ("seed", ctypes.c_int32), ("guided_matches", ctypes.c_int32),
                ("clusters_tried", ctypes.c_int32), ("grown_points", ctypes.c_int32), ("map_points", ctypes.c_int32),
                ("rotation_sigma_deg", ctypes.c_double), ("position_sigma_percent", ctypes.c_double)]


def _declare(name, restype, *argtypes):
    f = getattr(_lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


_P = ctypes.c_void_p
_declare("gridlight_status_string", ctypes.c_char_p, ctypes.c_int32)
_declare("gridlight_last_error_message", ctypes.c_char_p)
_declare("gridlight_runtime_version_string", ctypes.c_char_p)
_declare("gridlight_tracking_state_string", ctypes.c_char_p, ctypes.c_int32)
_declare("gridlight_rig_create_default", ctypes.c_int32, ctypes.POINTER(_P))
_declare("gridlight_rig_load", ctypes.c_int32, ctypes.c_char_p, ctypes.c_int32, ctypes.c_int32, ctypes.POINTER(_P))
_declare("gridlight_rig_get", ctypes.c_int32, _P, ctypes.POINTER(Intrinsics), ctypes.POINTER(Intrinsics), ctypes.POINTER(Pose))
_declare("gridlight_rig_destroy", None, _P)
_declare("gridlight_virtual_rig_create", ctypes.c_int32, _P, ctypes.POINTER(VirtualRigOptions), ctypes.POINTER(_P))
_declare("gridlight_virtual_rig_render", ctypes.c_int32, _P, ctypes.c_int32, ctypes.POINTER(Pose), ctypes.c_uint64,
         ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int32)
_declare("gridlight_virtual_rig_destroy", None, _P)
_declare("gridlight_session_create", ctypes.c_int32, _P, _P, ctypes.POINTER(_P))
_declare("gridlight_session_scan", ctypes.c_int32, _P, ctypes.POINTER(ImageView), ctypes.POINTER(ImageView), _P,
         ctypes.POINTER(_P))
_declare("gridlight_scan_get_info", ctypes.c_int32, _P, ctypes.POINTER(ScanInfo))
_declare("gridlight_scan_destroy", None, _P)
_declare("gridlight_session_track", ctypes.c_int32, _P, ctypes.POINTER(ImageView), ctypes.POINTER(FrameResult))
_declare("gridlight_session_destroy", None, _P)
_declare("gridlight_image_write", ctypes.c_int32, ctypes.POINTER(ImageView), ctypes.c_char_p)
_declare("gridlight_renderer_create", ctypes.c_int32, ctypes.c_void_p, ctypes.POINTER(_P))
_declare("gridlight_renderer_destroy", None, _P)
_declare("gridlight_renderer_add_shape", ctypes.c_int32, _P, ctypes.c_int32, ctypes.c_double,
         ctypes.POINTER(ctypes.c_double * 16), ctypes.POINTER(ctypes.c_int32))
_declare("gridlight_renderer_set_occluder", ctypes.c_int32, _P, _P)
_declare("gridlight_renderer_render", ctypes.c_int32, _P, ctypes.POINTER(Intrinsics), ctypes.POINTER(Pose),
         ctypes.POINTER(ImageView), ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int32, ctypes.c_int32)


def _call(name, *args):
    status = getattr(_lib, name)(*args)
    if status != 0:
        raise GridlightError(status, name)


def version():
    return _lib.gridlight_runtime_version_string().decode()


class _Handle:
    _destroy = None

    def __init__(self):
        self.handle = _P()

    def close(self):
        if self.handle:
            getattr(_lib, self._destroy)(self.handle)
            self.handle = _P()

    def __del__(self):
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Rig(_Handle):
    _destroy = "gridlight_rig_destroy"

    @classmethod
    def default(cls):
        rig = cls()
        _call("gridlight_rig_create_default", ctypes.byref(rig.handle))
        return rig

    @classmethod
    def load(cls, path, projector_size=(0, 0)):
        rig = cls()
        _call("gridlight_rig_load", path.encode(), projector_size[0], projector_size[1], ctypes.byref(rig.handle))
        return rig

    def camera(self):
        cam = Intrinsics()
        _call("gridlight_rig_get", self.handle, ctypes.byref(cam), None, None)
        return cam


class Frame:
    """A BGR8 image in a ctypes buffer, viewable by the C ABI."""

    def __init__(self, width, height):
        self.width, self.height, self.stride = width, height, width * 3
        self.buffer = (ctypes.c_uint8 * (self.stride * height))()

    def view(self, timestamp=0.0):
        return ImageView(ctypes.cast(self.buffer, ctypes.c_void_p), self.width, self.height, self.stride, PIXEL_BGR8, timestamp)

    def write(self, path):
        _call("gridlight_image_write", ctypes.byref(self.view()), path.encode())


class VirtualRig(_Handle):
    _destroy = "gridlight_virtual_rig_destroy"

    def __init__(self, rig, options=None):
        super().__init__()
        self.camera = rig.camera()
        _call("gridlight_virtual_rig_create", rig.handle, ctypes.byref(options or VirtualRigOptions()), ctypes.byref(self.handle))

    def render(self, what, cam_from_world=None, frame_index=0):
        frame = Frame(self.camera.width, self.camera.height)
        pose = ctypes.byref(cam_from_world) if cam_from_world is not None else None
        _call("gridlight_virtual_rig_render", self.handle, what, pose, frame_index, frame.buffer, len(frame.buffer), frame.stride)
        return frame


class Scan(_Handle):
    _destroy = "gridlight_scan_destroy"

    def info(self):
        info = ScanInfo()
        _call("gridlight_scan_get_info", self.handle, ctypes.byref(info))
        return info


class Session(_Handle):
    _destroy = "gridlight_session_destroy"

    def __init__(self, rig):
        super().__init__()
        _call("gridlight_session_create", rig.handle, None, ctypes.byref(self.handle))

    def scan(self, pattern_frame, reference_frame):
        scan = Scan()
        _call("gridlight_session_scan", self.handle, ctypes.byref(pattern_frame.view()), ctypes.byref(reference_frame.view()),
              None, ctypes.byref(scan.handle))
        return scan

    def track(self, frame, timestamp=0.0):
        result = FrameResult()
        _call("gridlight_session_track", self.handle, ctypes.byref(frame.view(timestamp)), ctypes.byref(result))
        return result


class RendererOptions(_Sized):
    _fields_ = [("struct_size", ctypes.c_uint32), ("width", ctypes.c_int32), ("height", ctypes.c_int32),
                ("msaa_samples", ctypes.c_int32), ("backend", ctypes.c_int32), ("distortion", ctypes.c_int32),
                ("near_plane", ctypes.c_double), ("far_plane", ctypes.c_double)]

    def __init__(self, **kwargs):
        kwargs.setdefault("msaa_samples", -1)
        super().__init__(**kwargs)


class Renderer(_Handle):
    _destroy = "gridlight_renderer_destroy"

    def __init__(self, camera):
        super().__init__()
        self.camera = camera
        options = RendererOptions(width=camera.width, height=camera.height)
        _call("gridlight_renderer_create", ctypes.byref(options), ctypes.byref(self.handle))

    def add_shape(self, shape, size, world_from_model):
        matrix = (ctypes.c_double * 16)(*world_from_model)
        object_id = ctypes.c_int32()
        _call("gridlight_renderer_add_shape", self.handle, shape, size, ctypes.byref(matrix), ctypes.byref(object_id))
        return object_id.value

    def set_occluder(self, scan):
        _call("gridlight_renderer_set_occluder", self.handle, scan.handle if scan else None)

    def render(self, cam_from_world, background):
        out = Frame(self.camera.width, self.camera.height)
        _call("gridlight_renderer_render", self.handle, ctypes.byref(self.camera), ctypes.byref(cam_from_world),
              ctypes.byref(background.view()), out.buffer, len(out.buffer), out.stride, PIXEL_BGR8)
        return out


def state_name(state):
    return _lib.gridlight_tracking_state_string(state).decode()
