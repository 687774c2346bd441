//! The optimality gap of `flyonic eval`: each successful episode's completion time over the
//! point-mass bound of its course.
