"""The bounds shadelab accepts, each stated once: images, scene values, lights, meshes, input
files, samples and the reference's memory (docs/limits.md says why each is what it is)."""

from __future__ import annotations

MAX_IMAGE_SIDE = 8192  # pixels per side of a rendered image or window
MAX_SCENE_COORD = 1e8  # |scene coordinate| (positions, translations, builtin sizes):
#                        float32 products of such values stay finite
MAX_INTENSITY = 1e6  # light intensities, material coefficients, background
MAX_SHININESS = 1e6  # the specular exponent
MAX_ROTATE_DEGREES = 1e6  # |rotation angle|: radians(1e6) keeps cos/sin accurate enough
MIN_SCALE = 1e-12  # |scale component|: a zero scale has no normals
MIN_FOV_Y = 1e-3  # degrees: narrower, 1/tan(fov/2) heads for float32 overflow (1e-300: inf)
MAX_LIGHTS = 8  # per kind; also the general (benchmark baseline) program's array size
MAX_MESH_FACES = 20_000_000  # triangles in one mesh (after instancing and triangulating)
MAX_MESH_VERTICES = 3 * MAX_MESH_FACES  # as many as a triangle soup of that size has
MAX_MESH_COORD = 1e18  # |coordinate| in a mesh file: float32 squared lengths stay finite
MAX_MESH_PARTS = 100_000  # parts of one file (glTF primitives x node instances; 3MF instances)
MAX_COMPONENT_DEPTH = 100  # 3MF component nesting: trimesh's graph grows super-linearly in it
MAX_UNBACKED_ELEMENTS = 1 << 20  # glTF accessor without a bufferView: no bytes bound its count
MAX_COMPRESSION_RATIO = 100  # OpenCTM MG1/MG2 data: declared bytes per byte in the file
DEFAULT_MAX_INPUT_MB = 256  # input file size, MB (2^20 bytes); SHADELAB_MAX_INPUT_MB or the
#                             commands' --max-input-mb override it (app/inputs.py)
MAX_SCENE_BYTES = 1 << 20  # a scene file: a page of TOML; tomllib takes seconds per MiB
MAX_SAMPLES = 16  # MSAA samples asked for; the driver's own maximum is checked too
REFERENCE_BYTES_PER_PIXEL = 300  # the NumPy reference's peak (with compare's GL frames): 284
#                                  measured at full coverage (docs/limits.md#the-reference-renderer)
REFERENCE_MAX_BYTES = 6 << 30  # a reference render estimated beyond this is refused
