// Tests of core/visibility/poisson_disk (issue 9).
