"""The best available truth of a rendered image, and its error: the analytic ray caster
(analytic.py), the stand-in Loop-subdivided with its creases kept for meshes without an
analytic form (stand_in.py), the choice between them (choice.py), the error statistics
(metrics.py) and perceptual units (perceptual.py). Neutral: the bench, the viewer, the
command line and the Python API all use these."""
