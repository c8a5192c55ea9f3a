//! The fixpoint on small games: verdicts, certificates accepted, and the formulas it
//! keeps.
