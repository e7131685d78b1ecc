# Module not built yet: see the issues.
