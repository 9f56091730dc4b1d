// Tests of core/viewpoints/completeness (issue 9).
