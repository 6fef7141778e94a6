//! Integration tests of rhythm-signals: the hand-like movements learned by the learner, recognised
//! against each other, and (ignored, by hand) surveyed beside real recordings.

mod learned;
mod recognition;
mod survey;
