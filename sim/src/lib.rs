//! Physics evaluation of a robot phenotype in rapier3d: world building, servos, controllers, behavioural traits.
