//! stance trajectory optimisation and the planner process
