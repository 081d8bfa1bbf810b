"""reliefdf: distance volumes for per-pixel displacement mapping.

Bake a height map (a numpy array or an image file) into a distance volume, read and write volumes
(.vdb, .exr), and trace view rays through them on all cores. The same libraries as the `reliefdf`
command line; the same options, defaults and one-line error messages. Also the image metrics the
benchmarks use (psnr, ssim).

Errors: ValueError for a bad argument, reliefdf.Error (an OSError) for a file that is missing,
unreadable or invalid. A failed write leaves no file behind.
"""
from ._reliefdf import Error, Tracer, Volume, __version__, bake, bake_file, psnr, read, ssim

__all__ = ["Error", "Tracer", "Volume", "__version__", "bake", "bake_file", "psnr", "read", "ssim"]

# Named by the package rather than its extension module: in tracebacks, and for pickle (a Dask
# worker's exception travels by name).
Error.__module__ = __name__
