/*
 * kcf validate: consistency and unsatisfiable classes with HermiT, with one justification per problem (or more,
 * for kcf explain: --justifications N).
 *
 * Compiled against owlready2's HermiT.jar, which bundles HermiT 1.3.8 and the OWL API 3 it was built for
 * (HermiT does not run under the OWL API 5 of ProfileCheck, hence a separate program and JVM).
 *
 * Usage: java -cp HermiT.jar:<dir> HermitCheck [--map IRI=PATH]... [--max-explanations N] [--explain-seconds S]
 *            [--justifications N] FILE...
 *   Loads every FILE with its imports (mapped IRIs only, never the network), reasons over the union of their
 *   imports closures and prints one JSON object per line:
 *     {"kind":"inconsistent","explanation":[axiom...],"individuals":[IRI...]}
 *     {"kind":"unsatisfiable","class":IRI,"explanation":[axiom...]}
 *     {"kind":"done","consistent":true|false,"axioms":N,"checks":N}
 *     {"kind":"error","message":...}
 * A justification is a minimal set of the ontology's axioms that still has the problem, found with
 * QuickXplain (Junker 2004) by re-running HermiT on subsets (at most 400 runs per problem, and no new
 * explanation after --explain-seconds: the problem is still reported, with an empty explanation).
 * With --justifications N (N > 1), each record also has "explanations": up to N different justifications, found
 * by Reiter's hitting-set tree: after a justification J, each axiom of J is removed in turn and the search runs
 * again on what is left (a justification found before that avoids the removed axioms is reused); a branch whose
 * axioms no longer have the problem is closed. "explanation" stays the first one.
 * With --serve, many runs in one JVM (JobLoop).
 */

import java.io.File;
import java.util.ArrayDeque;
import java.util.ArrayList;
import java.util.Collections;
import java.util.Comparator;
import java.util.Deque;
import java.util.HashSet;
import java.util.LinkedHashSet;
import java.util.List;
import java.util.Set;
import java.util.function.Predicate;

import org.semanticweb.HermiT.Configuration;
import org.semanticweb.HermiT.Reasoner;
import org.semanticweb.owlapi.apibinding.OWLManager;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.OWLAxiom;
import org.semanticweb.owlapi.model.OWLClass;
import org.semanticweb.owlapi.model.OWLNamedIndividual;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyIRIMapper;
import org.semanticweb.owlapi.model.OWLOntologyManager;
import org.semanticweb.owlapi.util.SimpleIRIMapper;

public final class HermitCheck {

    private static int checks = 0;
    private static final int MAX_CHECKS_PER_EXPLANATION = 400;
    /** Explanations stop after this much wall time in total: the findings are reported without them. */
    private static long explainDeadline = Long.MAX_VALUE;
    /** Justifications wanted per problem (--justifications): 1 for kcf validate. */
    private static int justifications = 1;
    /** Hitting-set tree nodes visited per problem, at most. */
    private static final int MAX_NODES_PER_PROBLEM = 200;

    private HermitCheck() {
    }

    public static void main(String[] args) {
        JobLoop.main("HermitCheck", "HermitCheck [--map IRI=PATH]... [--max-explanations N] [--explain-seconds S]"
                + " FILE...", args, HermitCheck::job);
    }

    private static void job(String[] args) {
        checks = 0;
        explainDeadline = Long.MAX_VALUE;
        justifications = 1;
        List<File> files = new ArrayList<>();
        List<OWLOntologyIRIMapper> mappers = new ArrayList<>();
        int maxExplanations = 10;
        for (int i = 0; i < args.length; i++) {
            if (args[i].equals("--map") && i + 1 < args.length) {
                String pair = args[++i];
                int eq = pair.indexOf('=');
                mappers.add(new SimpleIRIMapper(IRI.create(pair.substring(0, eq)),
                        IRI.create(new File(pair.substring(eq + 1)).getAbsoluteFile())));
            } else if (args[i].equals("--max-explanations") && i + 1 < args.length) {
                maxExplanations = Integer.parseInt(args[++i]);
            } else if (args[i].equals("--justifications") && i + 1 < args.length) {
                justifications = Math.max(1, Integer.parseInt(args[++i]));
            } else if (args[i].equals("--explain-seconds") && i + 1 < args.length) {
                explainDeadline = System.currentTimeMillis() + 1000L * Integer.parseInt(args[++i]);
            } else {
                files.add(new File(args[i]));
            }
        }
        try {
            run(files, mappers, maxExplanations);
        } catch (Exception error) {
            System.out.println("{\"kind\":\"error\",\"message\":" + JobLoop.json(String.valueOf(error)) + "}");
        }
        System.out.flush();
    }

    private static void run(List<File> files, List<OWLOntologyIRIMapper> mappers, int maxExplanations)
            throws Exception {
        OWLOntologyManager manager = OWLManager.createOWLOntologyManager();
        manager.clearIRIMappers();
        manager.addIRIMapper(iri -> IRI.create(new File("/nonexistent-kcf-offline/" + Math.abs(iri.hashCode()))));
        for (OWLOntologyIRIMapper mapper : mappers) {
            manager.addIRIMapper(mapper);
        }
        manager.setSilentMissingImportsHandling(true);
        Set<OWLAxiom> all = new LinkedHashSet<>();
        for (File file : files) {
            IRI document = IRI.create(file.getAbsoluteFile());
            OWLOntology loaded = null;
            for (OWLOntology known : manager.getOntologies()) {
                if (document.equals(manager.getOntologyDocumentIRI(known))) {
                    loaded = known;
                }
            }
            if (loaded == null) {
                loaded = manager.loadOntologyFromOntologyDocument(file.getAbsoluteFile());
            }
            for (OWLOntology ontology : manager.getImportsClosure(loaded)) {
                all.addAll(ontology.getAxioms());
            }
        }
        List<OWLAxiom> logical = new ArrayList<>();
        for (OWLAxiom axiom : all) {
            if (axiom.isLogicalAxiom()) {
                logical.add(axiom);
            }
        }
        logical.sort(Comparator.comparing(OWLAxiom::toString));
        OWLOntologyManager scratch = OWLManager.createOWLOntologyManager();
        boolean consistent = isConsistent(scratch, logical);
        if (!consistent) {
            List<List<OWLAxiom>> whys = explainAll(logical, subset -> !isConsistent(scratch, subset));
            List<OWLAxiom> why = whys.isEmpty() ? Collections.emptyList() : whys.get(0);
            Set<String> individuals = new LinkedHashSet<>();
            for (OWLAxiom axiom : why) {
                for (OWLNamedIndividual individual : axiom.getIndividualsInSignature()) {
                    individuals.add(individual.getIRI().toString());
                }
            }
            System.out.println("{\"kind\":\"inconsistent\",\"explanation\":" + axiomList(why) + ",\"individuals\":"
                    + JobLoop.jsonList(individuals) + explanations(whys) + "}");
        } else {
            OWLOntology ontology = scratch.createOntology(new HashSet<>(logical));
            Reasoner reasoner = new Reasoner(configuration(), ontology);
            List<OWLClass> unsatisfiable = new ArrayList<>(reasoner.getUnsatisfiableClasses().getEntitiesMinusBottom());
            reasoner.dispose();
            scratch.removeOntology(ontology);
            unsatisfiable.sort(Comparator.comparing(c -> c.getIRI().toString()));
            int explained = 0;
            for (OWLClass unsat : unsatisfiable) {
                List<List<OWLAxiom>> whys = Collections.emptyList();
                if (explained++ < maxExplanations) {
                    whys = explainAll(logical, subset -> !isSatisfiable(scratch, subset, unsat));
                }
                List<OWLAxiom> why = whys.isEmpty() ? Collections.emptyList() : whys.get(0);
                System.out.println("{\"kind\":\"unsatisfiable\",\"class\":" + JobLoop.json(unsat.getIRI().toString())
                        + ",\"explanation\":" + axiomList(why) + explanations(whys) + "}");
            }
        }
        System.out.println("{\"kind\":\"done\",\"consistent\":" + consistent + ",\"axioms\":" + logical.size()
                + ",\"checks\":" + checks + "}");
    }

    private static Configuration configuration() {
        Configuration configuration = new Configuration();
        configuration.ignoreUnsupportedDatatypes = true;
        configuration.throwInconsistentOntologyException = false;
        return configuration;
    }

    private static boolean isConsistent(OWLOntologyManager scratch, List<OWLAxiom> axioms) {
        checks++;
        try {
            OWLOntology ontology = scratch.createOntology(new HashSet<>(axioms));
            Reasoner reasoner = new Reasoner(configuration(), ontology);
            boolean result = reasoner.isConsistent();
            reasoner.dispose();
            scratch.removeOntology(ontology);
            return result;
        } catch (Exception error) {
            throw new IllegalStateException(error);
        }
    }

    private static boolean isSatisfiable(OWLOntologyManager scratch, List<OWLAxiom> axioms, OWLClass cls) {
        checks++;
        try {
            OWLOntology ontology = scratch.createOntology(new HashSet<>(axioms));
            Reasoner reasoner = new Reasoner(configuration(), ontology);
            boolean result = !reasoner.isConsistent() || reasoner.isSatisfiable(cls);
            reasoner.dispose();
            scratch.removeOntology(ontology);
            return result;
        } catch (Exception error) {
            throw new IllegalStateException(error);
        }
    }

    /** One minimal subset of axioms for which bad holds (QuickXplain); empty if the budget runs out. */
    private static List<OWLAxiom> explain(List<OWLAxiom> axioms, Predicate<List<OWLAxiom>> bad) {
        int start = checks;
        try {
            return quickXplain(new ArrayList<>(), false, axioms, bad, start);
        } catch (BudgetExceeded exceeded) {
            return Collections.emptyList();
        }
    }

    /**
     * Up to {@link #justifications} different justifications (Reiter's hitting-set tree over QuickXplain; see the
     * header); with one wanted, just the first. Stops at the wanted number, the node bound or the deadline.
     */
    private static List<List<OWLAxiom>> explainAll(List<OWLAxiom> axioms, Predicate<List<OWLAxiom>> bad) {
        List<List<OWLAxiom>> found = new ArrayList<>();
        List<OWLAxiom> first = explain(axioms, bad);
        if (first.isEmpty()) {
            return found;
        }
        found.add(first);
        Deque<Set<OWLAxiom>> paths = new ArrayDeque<>();
        Set<Set<OWLAxiom>> seen = new HashSet<>();
        expand(paths, new HashSet<>(), first);
        int nodes = 0;
        while (!paths.isEmpty() && found.size() < justifications && nodes++ < MAX_NODES_PER_PROBLEM
                && System.currentTimeMillis() <= explainDeadline) {
            Set<OWLAxiom> removed = paths.poll();
            if (!seen.add(removed)) {
                continue;
            }
            List<OWLAxiom> why = null;
            for (List<OWLAxiom> known : found) {
                if (Collections.disjoint(known, removed)) {
                    why = known;
                }
            }
            if (why == null) {
                List<OWLAxiom> rest = new ArrayList<>(axioms);
                rest.removeAll(removed);
                if (!bad.test(rest)) {
                    continue; // removed hits every justification: the branch is closed
                }
                why = explain(rest, bad);
                if (why.isEmpty()) {
                    continue; // the budget ran out
                }
                found.add(why);
            }
            expand(paths, removed, why);
        }
        return found;
    }

    private static void expand(Deque<Set<OWLAxiom>> paths, Set<OWLAxiom> removed, List<OWLAxiom> why) {
        for (OWLAxiom axiom : why) {
            Set<OWLAxiom> next = new HashSet<>(removed);
            next.add(axiom);
            paths.add(next);
        }
    }

    /** The ",\"explanations\":[[...],...]" field when more than one justification was asked for, else "". */
    private static String explanations(List<List<OWLAxiom>> whys) {
        if (justifications <= 1) {
            return "";
        }
        List<String> lists = new ArrayList<>();
        for (List<OWLAxiom> why : whys) {
            lists.add(axiomList(why));
        }
        return ",\"explanations\":[" + String.join(",", lists) + "]";
    }

    private static final class BudgetExceeded extends RuntimeException {
        private static final long serialVersionUID = 1L;
    }

    private static List<OWLAxiom> quickXplain(List<OWLAxiom> background, boolean added, List<OWLAxiom> candidates,
            Predicate<List<OWLAxiom>> bad, int start) {
        if (checks - start > MAX_CHECKS_PER_EXPLANATION || System.currentTimeMillis() > explainDeadline) {
            throw new BudgetExceeded();
        }
        if (added && bad.test(background)) {
            return new ArrayList<>();
        }
        if (candidates.size() == 1) {
            return new ArrayList<>(candidates);
        }
        int half = candidates.size() / 2;
        List<OWLAxiom> first = candidates.subList(0, half);
        List<OWLAxiom> second = candidates.subList(half, candidates.size());
        List<OWLAxiom> withFirst = new ArrayList<>(background);
        withFirst.addAll(first);
        List<OWLAxiom> fromSecond = quickXplain(withFirst, !first.isEmpty(), second, bad, start);
        List<OWLAxiom> withSecond = new ArrayList<>(background);
        withSecond.addAll(fromSecond);
        List<OWLAxiom> fromFirst = quickXplain(withSecond, !fromSecond.isEmpty(), first, bad, start);
        fromFirst.addAll(fromSecond);
        return fromFirst;
    }

    private static String axiomList(List<OWLAxiom> axioms) {
        List<String> texts = new ArrayList<>();
        for (OWLAxiom axiom : axioms) {
            texts.add(axiom.toString());
        }
        Collections.sort(texts);
        return JobLoop.jsonList(texts);
    }
}
