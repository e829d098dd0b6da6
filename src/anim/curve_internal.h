/* Helpers shared by the curve sources (curve.c, curve_tangents.c, curve_json.c). Not
 * installed. */
#ifndef MAREYI_CURVE_INTERNAL_H
#define MAREYI_CURVE_INTERNAL_H

/* u in [0, 1] with x(u) = t for the monotone cubic Bézier with control abscissae x[0..3]
 * (Newton with a bisection safeguard). */
double mareyi_bezier_solve(const double x[4], double t);

#endif
