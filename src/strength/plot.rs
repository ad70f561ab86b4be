//! Plots of strength surfaces (being written).
