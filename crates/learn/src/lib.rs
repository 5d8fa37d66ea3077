//! swarmtwin's learners: PS-MAPPO for the experts and as the MA-GAIL generator
//! (issue 3), then MA-GAIL, BC and PS-AIRL for reconstruction (issue 5), on burn's
//! `flex` CPU backend. Nothing is built here yet: the foundation (issue 2) only
//! lays out the crate so that the dependency graph of ARCHITECTURE.md holds.
