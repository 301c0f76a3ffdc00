"""The quadrotor with its stabilising inner loop, chapter 5."""
