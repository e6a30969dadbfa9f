"""Built-in skill plugins: poking, pivoting, pushing, wrapping."""
