"""curvepatch.geometry: the float64 CPU reference for every curve and surface model.

Pure numpy; imports no GL. Every evaluator is vectorized over parameter
arrays: parameters of shape ``S`` give points of shape ``S + (d,)``.
"""

from .validation import DomainError, GeometryError
from .bernstein import bernstein, bernstein_derivative, de_casteljau, de_casteljau_pyramid
from .bezier import BezierCurve
from .curve import BezierNets, Curve, CurveFamily, NativeCurve
from .surface import Surface, Surfaces

# -- curves: Bezier family, conics, Hermite, flattening --
from .bernstein import bernstein_min_abs, bernstein_product, bernstein_roots, de_casteljau_split
from .conics import circle, circular_arc
from .flatten import chord_distance_bound, polyline_deviation, second_derivative_bound, segments_for_tolerance
from .hermite import HermiteCurve, HermiteSpline, hermite_coefficients

# -- parametric expression curves and quaternions --
from .expression import ExpressionError, parse_expression
from .parametric import ParametricCurve, parametric_presets
from .quaternion import Quaternion, hamilton_product, reflect, slerp

# -- splines: Catmull-Rom, B-spline/NURBS, kappa-curves --
from .catmull_rom import CatmullRomSpline
from .kappa import ConvergenceWarning, KappaCurve
from .hair import HairStrands, hair_strands
from .bspline import BSplineCurve, nurbs_arc, nurbs_circle, periodic_bspline
from .knots import clamped_knots, de_boor, knot_domain, uniform_knots, validate_knots
from .spline_interpolation import interpolating_bspline, solve_banded

# -- surfaces: patches, B-spline/NURBS surfaces, patch sets, meshes --
from .bspline_surface import (
    BSplineSurface,
    extrude,
    nurbs_cylinder,
    nurbs_sphere,
    nurbs_torus,
    ruled,
    surface_of_revolution,
)
from .area import surface_area
from .intersect import CurveIntersections, intersect_curves, self_intersections
from .mesh import Mesh, load_mesh, load_obj, load_ply, load_stl
from .models import DEMO_MODELS, TEA_SET, demo_model, tea_set, tea_set_path, teacup, teapot, teaspoon
from .patch import BezierPatch
from .patchset import EdgeContinuity, PatchSet, SharedEdge
from .tessellate import chordal_error_bound, edge_segment_count, patch_segment_counts, tessellation_levels
