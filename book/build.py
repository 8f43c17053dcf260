"""Placeholder until the book builder lands: builds nothing but must not fail."""
print("book: no chapters yet")
