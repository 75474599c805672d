//! Learning rewards from demonstrations: soft value iteration, visitation frequencies, MaxEnt IRL.
