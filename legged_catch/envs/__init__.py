"""Tasks: the generic legged-robot task and the ANYmal C catching task built on it."""
