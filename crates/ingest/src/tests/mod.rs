//! Unit tests of ingestion: robot names, foreign recordings of every timing
//! (written by a generator of our own, not the motion layer), our own pool
//! bags, and odd channels.

pub(super) mod foreign;
mod names;
mod odd;
mod own;
mod variants;
