/*
 * kcf protege: open an ontology and save it again exactly as Protégé would, with the OWL API (Protégé's library).
 *
 * Usage: java -cp <owlapi jars> RoundTrip [--map IRI=PATH]... --save turtle|rdfxml|owlxml=DIR... [--base DIR]
 *            [--add IRI=FILE.ofn]... ROOT
 *   Loads ROOT (Turtle, RDF/XML, OWL/XML, functional or Manchester syntax) with its imports resolved through the
 *   --map pairs only (never the network: an import that is not mapped is an error), optionally adds the axioms of
 *   each --add file (OWL functional syntax) to the ontology IRI (what a Protégé user does with the active ontology
 *   set to it), then saves EVERY ontology of the imports closure to its own file under --out, at the path it had
 *   relative to --base (default: ROOT's folder), once per --save, in that format's DIR: Turtle (TurtleDocumentFormat, the format Protégé keeps for a file
 *   it opened as Turtle) under the same file name, RDF/XML (RDFXMLDocumentFormat) under the name with ".owl",
 *   OWL/XML (OWLXMLDocumentFormat) under the name with ".owx".
 *   The prefixes of the loaded document are kept, as Protégé keeps them. Each file is written to a temporary file
 *   and moved into place. One JSON object per line on stdout:
 *     {"kind":"saved","ontology":IRI,"source":PATH,"file":PATH,"format":"turtle","axioms":N}
 * Exit status: 0 on success, 1 if loading, an addition or a save fails (message on stderr), 3 on a usage error.
 *
 * Debian's libowlapi-java (OWL API 5.1.20) registers parsers and storers through Guice injection; without the full
 * injection set OWLManager's lists hold null entries, so the native parsers and storers are registered here.
 */

import java.io.File;
import java.io.FileOutputStream;
import java.io.OutputStream;
import java.nio.file.Files;
import java.nio.file.Path;
import java.nio.file.StandardCopyOption;
import java.util.ArrayList;
import java.util.Comparator;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;
import java.util.stream.Collectors;

import org.semanticweb.owlapi.apibinding.OWLManager;
import org.semanticweb.owlapi.formats.OWLXMLDocumentFormat;
import org.semanticweb.owlapi.formats.PrefixDocumentFormat;
import org.semanticweb.owlapi.formats.RDFXMLDocumentFormat;
import org.semanticweb.owlapi.formats.TurtleDocumentFormat;
import org.semanticweb.owlapi.functional.parser.OWLFunctionalSyntaxOWLParserFactory;
import org.semanticweb.owlapi.io.FileDocumentSource;
import org.semanticweb.owlapi.manchestersyntax.parser.ManchesterOWLSyntaxOntologyParserFactory;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.MissingImportHandlingStrategy;
import org.semanticweb.owlapi.model.OWLAxiom;
import org.semanticweb.owlapi.model.OWLDocumentFormat;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyIRIMapper;
import org.semanticweb.owlapi.model.OWLOntologyLoaderConfiguration;
import org.semanticweb.owlapi.model.OWLOntologyManager;
import org.semanticweb.owlapi.owlxml.parser.OWLXMLParserFactory;
import org.semanticweb.owlapi.owlxml.renderer.OWLXMLStorerFactory;
import org.semanticweb.owlapi.rdf.rdfxml.parser.RDFXMLParserFactory;
import org.semanticweb.owlapi.rdf.rdfxml.renderer.RDFXMLStorerFactory;
import org.semanticweb.owlapi.rdf.turtle.parser.TurtleOntologyParserFactory;
import org.semanticweb.owlapi.rdf.turtle.renderer.TurtleStorerFactory;
import org.semanticweb.owlapi.util.SimpleIRIMapper;

public final class RoundTrip {

    private RoundTrip() {
    }

    public static void main(String[] args) {
        JobLoop.main("RoundTrip", "RoundTrip [--map IRI=PATH]... --save turtle|rdfxml|owlxml=DIR... [--base DIR]"
                + " [--add IRI=FILE.ofn]... ROOT", args, RoundTrip::job);
    }

    private static void job(String[] args) throws Exception {
        List<OWLOntologyIRIMapper> mappers = new ArrayList<>();
        Map<String, File> additions = new LinkedHashMap<>();
        Map<String, File> saves = new LinkedHashMap<>();
        File base = null;
        File root = null;
        for (int i = 0; i < args.length; i++) {
            String arg = args[i];
            boolean hasValue = i + 1 < args.length;
            if (arg.equals("--map") && hasValue) {
                String[] pair = split(args[++i], "--map");
                mappers.add(new SimpleIRIMapper(IRI.create(pair[0]), IRI.create(new File(pair[1]).getAbsoluteFile())));
            } else if (arg.equals("--add") && hasValue) {
                String[] pair = split(args[++i], "--add");
                additions.put(pair[0], new File(pair[1]));
            } else if (arg.equals("--save") && hasValue) {
                String[] pair = split(args[++i], "--save");
                if (!pair[0].equals("turtle") && !pair[0].equals("rdfxml") && !pair[0].equals("owlxml")) {
                    usage("--save wants turtle=DIR, rdfxml=DIR or owlxml=DIR, got " + args[i]);
                }
                saves.put(pair[0], new File(pair[1]).getAbsoluteFile());
            } else if (arg.equals("--base") && hasValue) {
                base = new File(args[++i]).getAbsoluteFile();
            } else if (arg.startsWith("--")) {
                usage("unknown option or missing value: " + arg);
            } else if (root == null) {
                root = new File(arg).getAbsoluteFile();
            } else {
                usage("one ROOT file only, got " + root + " and " + arg);
            }
        }
        if (root == null || saves.isEmpty()) {
            usage("ROOT and at least one --save FORMAT=DIR are required");
        }
        base = base == null ? root.getParentFile() : base;
        run(manager(mappers), root, base, saves, additions);
    }

    /** A manager with the native parsers and storers, resolving imports through the mappers only. */
    private static OWLOntologyManager manager(List<OWLOntologyIRIMapper> mappers) {
        OWLOntologyManager manager = OWLManager.createOWLOntologyManager();
        manager.getOntologyParsers().clear();
        manager.getOntologyParsers().add(new TurtleOntologyParserFactory());
        manager.getOntologyParsers().add(new RDFXMLParserFactory());
        manager.getOntologyParsers().add(new OWLXMLParserFactory());
        manager.getOntologyParsers().add(new OWLFunctionalSyntaxOWLParserFactory());
        manager.getOntologyParsers().add(new ManchesterOWLSyntaxOntologyParserFactory());
        manager.getOntologyStorers().clear();
        manager.getOntologyStorers().add(new TurtleStorerFactory());
        manager.getOntologyStorers().add(new RDFXMLStorerFactory());
        manager.getOntologyStorers().add(new OWLXMLStorerFactory());
        manager.getIRIMappers().clear();
        // Offline: an IRI that is not mapped goes to a file that does not exist, so its import fails.
        manager.getIRIMappers().add(iri -> IRI.create(new File("/nonexistent-kcf-offline/" + Math.abs(iri.hashCode()))));
        for (OWLOntologyIRIMapper mapper : mappers) {
            manager.getIRIMappers().add(mapper); // added last = consulted first
        }
        return manager;
    }

    private static void run(OWLOntologyManager manager, File root, File base, Map<String, File> saves,
            Map<String, File> additions) throws Exception {
        OWLOntologyLoaderConfiguration config = new OWLOntologyLoaderConfiguration()
                .setMissingImportHandlingStrategy(MissingImportHandlingStrategy.THROW_EXCEPTION)
                .setReportStackTraces(false);
        OWLOntology ontology = manager.loadOntologyFromOntologyDocument(new FileDocumentSource(root), config);
        List<OWLOntology> closure = ontology.importsClosure()
                .sorted(Comparator.comparing(o -> manager.getOntologyDocumentIRI(o).toString()))
                .collect(Collectors.toList());
        for (Map.Entry<String, File> addition : additions.entrySet()) {
            add(manager, closure, addition.getKey(), addition.getValue());
        }
        for (OWLOntology member : closure) {
            for (Map.Entry<String, File> save : saves.entrySet()) {
                save(manager, member, base, save.getValue(), save.getKey());
            }
        }
    }

    /** Adds the axioms of an OWL functional syntax file to the ontology of the closure called iri. */
    private static void add(OWLOntologyManager manager, List<OWLOntology> closure, String iri, File file)
            throws Exception {
        OWLOntology target = null;
        for (OWLOntology member : closure) {
            if (member.getOntologyID().getOntologyIRI().map(IRI::toString).orElse("").equals(iri)) {
                target = member;
            }
        }
        if (target == null) {
            throw new IllegalArgumentException("--add: no ontology " + iri + " in the imports closure");
        }
        OWLOntologyManager scratch = manager(List.of());
        OWLOntology edit = scratch.loadOntologyFromOntologyDocument(new FileDocumentSource(file),
                new OWLOntologyLoaderConfiguration().setReportStackTraces(false));
        List<OWLAxiom> axioms = edit.axioms().collect(Collectors.toList());
        manager.addAxioms(target, axioms.stream());
    }

    private static void save(OWLOntologyManager manager, OWLOntology ontology, File base, File out, String format)
            throws Exception {
        File source = new File(manager.getOntologyDocumentIRI(ontology).toURI());
        Path relative = base.toPath().relativize(source.toPath());
        if (relative.startsWith("..")) {
            relative = source.toPath().getFileName();
        }
        String name = relative.toString();
        if (!format.equals("turtle")) {
            int dot = name.lastIndexOf('.');
            name = (dot > name.lastIndexOf(File.separatorChar) && dot > 0 ? name.substring(0, dot) : name)
                    + (format.equals("rdfxml") ? ".owl" : ".owx");
        }
        File target = new File(out, name);
        target.getParentFile().mkdirs();
        PrefixDocumentFormat document = format.equals("turtle") ? new TurtleDocumentFormat()
                : format.equals("rdfxml") ? new RDFXMLDocumentFormat() : new OWLXMLDocumentFormat();
        OWLDocumentFormat loaded = manager.getOntologyFormat(ontology);
        if (loaded != null && loaded.isPrefixOWLDocumentFormat()) {
            document.copyPrefixesFrom(loaded.asPrefixOWLDocumentFormat());
        }
        File temporary = File.createTempFile("." + target.getName() + "-", ".tmp", target.getParentFile());
        try (OutputStream stream = new FileOutputStream(temporary)) {
            manager.saveOntology(ontology, document, stream);
        } catch (Exception error) {
            temporary.delete();
            throw error;
        }
        Files.move(temporary.toPath(), target.toPath(), StandardCopyOption.REPLACE_EXISTING,
                StandardCopyOption.ATOMIC_MOVE);
        String iri = ontology.getOntologyID().getOntologyIRI().map(IRI::toString).orElse("");
        System.out.println("{\"kind\":\"saved\",\"ontology\":" + JobLoop.json(iri) + ",\"source\":" + JobLoop.json(source.getPath())
                + ",\"file\":" + JobLoop.json(target.getPath()) + ",\"format\":" + JobLoop.json(format) + ",\"axioms\":"
                + ontology.getAxiomCount() + "}");
    }

    private static String[] split(String pair, String option) {
        int eq = pair.indexOf('=');
        if (eq <= 0) {
            usage(option + " wants NAME=VALUE, got " + pair);
        }
        return new String[] {pair.substring(0, eq), pair.substring(eq + 1)};
    }

    private static void usage(String message) {
        throw new JobLoop.UsageError(message);
    }
}
