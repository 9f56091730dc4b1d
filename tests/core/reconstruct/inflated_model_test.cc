// Tests of core/reconstruct/inflated_model (issue 9).
