"""The paper's experiments (section 7): instance generators, the resumable runner, the reports."""
