-- heredity run database, schema 4: each parent's share of its child.

-- The first parent's share of the child's genes, for the body's and for the brain's (robot::Shares); the
-- second parent gave the rest. Written by the breeding master; NULL in generation 0 and for children bred
-- before schema 4, whose shares can be recomputed by breeding them again (analysis does).
ALTER TABLE individuals ADD COLUMN parent1_body_share REAL;
ALTER TABLE individuals ADD COLUMN parent1_brain_share REAL;

UPDATE meta SET value = '4' WHERE key = 'schema';
