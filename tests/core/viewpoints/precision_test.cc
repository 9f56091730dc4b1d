// Tests of core/viewpoints/precision (issue 9).
