// Tests of core/reconstruct/target_mesh (issue 9).
