"""Shared test vectors: sims controller steps replayed on recorded lecture inputs."""
