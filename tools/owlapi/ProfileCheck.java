/*
 * kcf validate: OWL 2 DL profile check with the OWL API (the library Protégé is built on).
 *
 * Usage: java -cp <owlapi jars> ProfileCheck [--map IRI=PATH]... [--profile DL|EL|QL|RL]... FILE...
 *   Loads every FILE (Turtle, RDF/XML, OWL/XML, functional or Manchester syntax) with its imports resolved
 *   through the --map pairs only (never the network: an import that is not mapped is skipped silently; kcf's
 *   import check reports it), runs each --profile (OWL2DLProfile, OWL2ELProfile, OWL2QLProfile, OWL2RLProfile;
 *   default DL alone) over each ontology's imports closure and prints one JSON object per line on stdout:
 *     {"kind":"violation","profile":"DL","file":...,"ontology":...,"type":...,"axiom":...,"entities":[...],
 *      "message":...}
 *     {"kind":"parse-error","file":...,"line":N,"message":...}
 *     {"kind":"ok","file":...,"ontology":...,"axioms":N}
 * Exit status: 0 (the violations are data, not a failure), 3 on a usage error. With --serve, many runs in one
 * JVM (JobLoop).
 *
 * Debian's libowlapi-java (OWL API 5.1.20) registers its parsers through rdf4j/Guice injection; without the
 * full injection set OWLManager's parser list holds null entries, so the native parsers are registered here.
 */

import java.io.File;
import java.util.ArrayList;
import java.util.LinkedHashMap;
import java.util.LinkedHashSet;
import java.util.List;
import java.util.Map;
import java.util.Set;
import java.util.regex.Matcher;
import java.util.regex.Pattern;

import org.semanticweb.owlapi.apibinding.OWLManager;
import org.semanticweb.owlapi.functional.parser.OWLFunctionalSyntaxOWLParserFactory;
import org.semanticweb.owlapi.io.FileDocumentSource;
import org.semanticweb.owlapi.manchestersyntax.parser.ManchesterOWLSyntaxOntologyParserFactory;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.MissingImportHandlingStrategy;
import org.semanticweb.owlapi.model.OWLAxiom;
import org.semanticweb.owlapi.model.OWLEntity;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyIRIMapper;
import org.semanticweb.owlapi.model.OWLOntologyLoaderConfiguration;
import org.semanticweb.owlapi.model.OWLOntologyManager;
import org.semanticweb.owlapi.owlxml.parser.OWLXMLParserFactory;
import org.semanticweb.owlapi.profiles.OWL2DLProfile;
import org.semanticweb.owlapi.profiles.OWL2ELProfile;
import org.semanticweb.owlapi.profiles.OWL2QLProfile;
import org.semanticweb.owlapi.profiles.OWL2RLProfile;
import org.semanticweb.owlapi.profiles.OWLProfile;
import org.semanticweb.owlapi.profiles.OWLProfileReport;
import org.semanticweb.owlapi.profiles.OWLProfileViolation;
import org.semanticweb.owlapi.rdf.rdfxml.parser.RDFXMLParserFactory;
import org.semanticweb.owlapi.rdf.turtle.parser.TurtleOntologyParserFactory;
import org.semanticweb.owlapi.util.SimpleIRIMapper;

public final class ProfileCheck {

    private static final Pattern LINE = Pattern.compile("[Ll]ine[ :=]*(\\d+)");
    /** Violations already printed: an imported ontology's violation is reported once, not per importer. */
    private static final Set<String> SEEN = new LinkedHashSet<>();

    private ProfileCheck() {
    }

    public static void main(String[] args) {
        JobLoop.main("ProfileCheck", "ProfileCheck [--map IRI=PATH]... [--profile DL|EL|QL|RL]... FILE...", args,
                ProfileCheck::run);
    }

    private static void run(String[] args) {
        SEEN.clear();
        List<File> files = new ArrayList<>();
        OWLOntologyManager manager = OWLManager.createOWLOntologyManager();
        manager.getOntologyParsers().clear();
        manager.getOntologyParsers().add(new TurtleOntologyParserFactory());
        manager.getOntologyParsers().add(new RDFXMLParserFactory());
        manager.getOntologyParsers().add(new OWLXMLParserFactory());
        manager.getOntologyParsers().add(new OWLFunctionalSyntaxOWLParserFactory());
        manager.getOntologyParsers().add(new ManchesterOWLSyntaxOntologyParserFactory());
        manager.getIRIMappers().clear();
        List<OWLOntologyIRIMapper> mappers = new ArrayList<>();
        Map<String, OWLProfile> profiles = new LinkedHashMap<>();
        for (int i = 0; i < args.length; i++) {
            if (args[i].equals("--map") && i + 1 < args.length) {
                String pair = args[++i];
                int eq = pair.indexOf('=');
                if (eq < 0) {
                    throw new JobLoop.UsageError("--map wants IRI=PATH, got " + pair);
                }
                IRI iri = IRI.create(pair.substring(0, eq));
                mappers.add(new SimpleIRIMapper(iri, IRI.create(new File(pair.substring(eq + 1)).getAbsoluteFile())));
            } else if (args[i].equals("--profile") && i + 1 < args.length) {
                String name = args[++i];
                profiles.put(name, profileNamed(name));
            } else {
                files.add(new File(args[i]));
            }
        }
        if (files.isEmpty()) {
            throw new JobLoop.UsageError("no ontology file given");
        }
        // Offline: any IRI that is not mapped goes to a file that does not exist (a silent missing import).
        manager.getIRIMappers().add(iri -> IRI.create(new File("/nonexistent-kcf-offline/" + Math.abs(iri.hashCode()))));
        for (OWLOntologyIRIMapper mapper : mappers) {
            manager.getIRIMappers().add(mapper); // added last = consulted first
        }
        OWLOntologyLoaderConfiguration config = new OWLOntologyLoaderConfiguration()
                .setMissingImportHandlingStrategy(MissingImportHandlingStrategy.SILENT)
                .setReportStackTraces(false);
        if (profiles.isEmpty()) {
            profiles.put("DL", new OWL2DLProfile());
        }
        for (File file : files) {
            check(manager, config, profiles, file);
        }
        System.out.flush();
    }

    private static void check(OWLOntologyManager manager, OWLOntologyLoaderConfiguration config,
            Map<String, OWLProfile> profiles, File file) {
        OWLOntology ontology;
        try {
            IRI document = IRI.create(file.getAbsoluteFile());
            ontology = manager.getOntology(document);
            if (ontology == null) {
                for (OWLOntology loaded : manager.getOntologies()) {
                    if (document.equals(manager.getOntologyDocumentIRI(loaded))) {
                        ontology = loaded;
                    }
                }
            }
            if (ontology == null) {
                ontology = manager.loadOntologyFromOntologyDocument(new FileDocumentSource(file), config);
            }
        } catch (Exception error) {
            String message = String.valueOf(error.getMessage());
            Matcher line = LINE.matcher(message);
            String firstLine = message.strip().split("\n")[0];
            System.out.println("{\"kind\":\"parse-error\",\"file\":" + JobLoop.json(file.getPath()) + ",\"line\":"
                    + (line.find() ? line.group(1) : "null") + ",\"message\":" + JobLoop.json(firstLine) + "}");
            return;
        }
        String ontologyIri = ontology.getOntologyID().getOntologyIRI().map(IRI::toString).orElse("");
        for (Map.Entry<String, OWLProfile> profile : profiles.entrySet()) {
            report(profile.getKey(), profile.getValue().checkOntology(ontology), file, ontologyIri);
        }
        System.out.println("{\"kind\":\"ok\",\"file\":" + JobLoop.json(file.getPath()) + ",\"ontology\":" + JobLoop.json(ontologyIri)
                + ",\"axioms\":" + ontology.getAxiomCount() + "}");
    }

    /** DL, EL, QL or RL: the OWL API's profile of that name; a usage error otherwise. */
    private static OWLProfile profileNamed(String name) {
        switch (name) {
            case "DL":
                return new OWL2DLProfile();
            case "EL":
                return new OWL2ELProfile();
            case "QL":
                return new OWL2QLProfile();
            case "RL":
                return new OWL2RLProfile();
            default:
                throw new JobLoop.UsageError("--profile wants DL, EL, QL or RL, got " + name);
        }
    }

    private static void report(String profile, OWLProfileReport report, File file, String ontologyIri) {
        for (OWLProfileViolation violation : report.getViolations()) {
            OWLAxiom axiom = axiomOf(violation);
            String axiomText = axiom == null ? "" : axiom.toString();
            String message = violation.toString().strip().replace("\n", " ");
            if (!SEEN.add(profile + "|" + violation.getClass().getSimpleName() + "|" + axiomText + "|" + message)) {
                continue;
            }
            Set<String> entities = new LinkedHashSet<>();
            if (axiom != null) {
                for (OWLEntity entity : axiom.getSignature()) {
                    if (!entity.isBuiltIn()) {
                        entities.add(entity.getIRI().toString());
                    }
                }
            }
            Object expression = violation.getExpression();
            if (expression instanceof OWLEntity && !((OWLEntity) expression).isBuiltIn()) {
                entities.add(((OWLEntity) expression).getIRI().toString());
            } else if (expression instanceof IRI) {
                entities.add(expression.toString());
            }
            System.out.println("{\"kind\":\"violation\",\"profile\":" + JobLoop.json(profile) + ",\"file\":" + JobLoop.json(file.getPath()) + ",\"ontology\":"
                    + JobLoop.json(ontologyIri) + ",\"type\":" + JobLoop.json(violation.getClass().getSimpleName()) + ",\"axiom\":"
                    + JobLoop.json(axiomText) + ",\"entities\":" + JobLoop.jsonList(entities) + ",\"message\":" + JobLoop.json(message) + "}");
        }
    }

    /** The violation's axiom, or null: an ontology annotation by an undeclared property has none, and the OWL
     * API's getAxiom() then throws ("value cannot be null at this stage"). */
    private static OWLAxiom axiomOf(OWLProfileViolation violation) {
        try {
            return violation.getAxiom();
        } catch (IllegalStateException error) {
            return null;
        }
    }
}
